"""Who may connect: a TLS scheduler with the certificates of Dask's own configuration, and
a warning for plain tcp:// addresses."""

from __future__ import annotations

import ipaddress
import os
import socket
import subprocess
import sys
import time
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest

from abm import cli
from abm.store import Store

REPO = Path(__file__).resolve().parent.parent
DASK = str(Path(sys.executable).parent / "dask")


def make_certificates(folder: Path) -> dict[str, Path]:
    """A CA and one certificate (server and client use) signed by it, for 127.0.0.1."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

    now = datetime.now(UTC)

    def name(cn: str) -> x509.Name:
        return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, cn)])

    def pem_key(key) -> bytes:
        return key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                 serialization.NoEncryption())

    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca = (x509.CertificateBuilder().subject_name(name("abm CA")).issuer_name(name("abm CA"))
          .public_key(ca_key.public_key()).serial_number(x509.random_serial_number())
          .not_valid_before(now - timedelta(hours=1)).not_valid_after(now + timedelta(days=1))
          .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
          .sign(ca_key, hashes.SHA256()))
    key = ec.generate_private_key(ec.SECP256R1())
    cert = (x509.CertificateBuilder().subject_name(name("127.0.0.1")).issuer_name(ca.subject)
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(now - timedelta(hours=1)).not_valid_after(now + timedelta(days=1))
            .add_extension(x509.SubjectAlternativeName([
                x509.DNSName("localhost"), x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]),
                critical=False)
            .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH,
                                                  ExtendedKeyUsageOID.CLIENT_AUTH]), critical=False)
            .sign(ca_key, hashes.SHA256()))
    paths = {"ca": folder / "ca.pem", "cert": folder / "cert.pem", "key": folder / "key.pem"}
    paths["ca"].write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    paths["cert"].write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    paths["key"].write_bytes(pem_key(key))
    return paths


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def tls_env(certs: dict[str, Path]) -> dict[str, str]:
    return {**os.environ,
            "DASK_DISTRIBUTED__COMM__TLS__CA_FILE": str(certs["ca"]),
            "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT": str(certs["cert"]),
            "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY": str(certs["key"])}


def test_a_run_through_a_tls_cluster_with_daskconfig_certificates(tmp_path):
    certs = make_certificates(tmp_path)
    port = free_port()
    address = f"tls://127.0.0.1:{port}"
    tls = ["--tls-ca-file", str(certs["ca"]), "--tls-cert", str(certs["cert"]),
           "--tls-key", str(certs["key"])]
    log = open(tmp_path / "cluster.log", "w")  # noqa: SIM115
    scheduler = subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--protocol", "tls", "--no-dashboard", *tls],
                                 stdout=log, stderr=log, cwd=REPO)
    worker = subprocess.Popen([DASK, "worker", address, "--nthreads", "1", "--nworkers", "1",
                               "--no-dashboard", "--no-nanny", *tls],
                              stdout=log, stderr=log, cwd=REPO)
    config = tmp_path / "t.yaml"
    config.write_text("experiment: tls\nt_max: 300\nseeds: 2\n")
    db = tmp_path / "tls.duckdb"
    try:
        # without the certificates in Dask's configuration: one line, nothing written
        bare = subprocess.run([sys.executable, "-m", "abm.cli", "run", str(config), "--db",
                               str(db), "--dask-scheduler", address, "--quiet"],
                              capture_output=True, text=True, cwd=tmp_path, timeout=60)
        assert bare.returncode == 2
        assert bare.stderr.strip().splitlines() == [bare.stderr.strip()]
        assert "TLS needs Dask's certificates" in bare.stderr and not db.exists()
        proc = subprocess.run([sys.executable, "-m", "abm.cli", "run", str(config), "--db",
                               str(db), "--dask-scheduler", address, "--dask-timeout", "60",
                               "--quiet"],
                              capture_output=True, text=True, cwd=tmp_path, env=tls_env(certs),
                              timeout=180)
    finally:
        for p in (worker, scheduler):
            p.terminate()
        for p in (worker, scheduler):
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        log.close()
    assert proc.returncode == 0, proc.stderr + (tmp_path / "cluster.log").read_text()[-2000:]
    assert "2 runs written" in proc.stdout
    assert "neither encrypted nor authenticated" not in proc.stderr
    with Store(db, read_only=True) as store:
        assert store.query("SELECT count(*) AS n FROM runs WHERE status = 'ok'").n[0] == 2


def test_a_plain_tcp_scheduler_gets_a_one_line_warning(tmp_path, capsys):
    from dask.distributed import LocalCluster

    config = tmp_path / "p.yaml"
    config.write_text("experiment: plain\nt_max: 300\nseeds: 1\n")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://",
                      host="127.0.0.1", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://")
        code = cli.main(["run", str(config), "--db", str(tmp_path / "p.duckdb"), "--quiet",
                         "--dask", cluster.scheduler_address])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    warnings = [line for line in captured.err.splitlines() if "warning" in line]
    assert len(warnings) == 1
    assert "neither encrypted nor authenticated" in warnings[0]
    assert "1 runs written" in captured.out


@pytest.mark.parametrize("address", ["tls://127.0.0.1:9"])
def test_a_tls_address_without_certificates_is_refused_before_connecting(tmp_path, capsys,
                                                                         address):
    config = tmp_path / "p.yaml"
    config.write_text("experiment: plain\nt_max: 300\n")
    started = time.monotonic()
    assert cli.main(["run", str(config), "--db", str(tmp_path / "x.duckdb"), "--dask",
                     address]) == 2
    assert time.monotonic() - started < 5
    assert "TLS needs Dask's certificates" in capsys.readouterr().err
    assert not (tmp_path / "x.duckdb").exists()

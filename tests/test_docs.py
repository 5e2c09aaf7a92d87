"""The README stays in step with the code: commands first, every config key documented."""

from __future__ import annotations

from pathlib import Path

from abm.config import CONFIG_KEYS

README = (Path(__file__).resolve().parent.parent / "README.md").read_text()


def test_readme_opens_with_the_two_commands():
    head = "\n".join(README.splitlines()[:8])
    assert "make demo" in head and "make test" in head


def test_readme_documents_every_configuration_key():
    missing = [k for k in CONFIG_KEYS if f"| `{k}` |" not in README]
    assert not missing, f"README lacks config keys {missing}"


def test_every_make_target_is_in_the_readme():
    makefile = (Path(__file__).resolve().parent.parent / "Makefile").read_text()
    targets = [line.split(":")[0] for line in makefile.splitlines() if "## " in line
               and not line.startswith("\t") and ":" in line]
    assert targets
    missing = [t for t in targets if t != "clean" and f"make {t}" not in README]
    assert not missing, missing

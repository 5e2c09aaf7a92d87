"""The documents stay in step with the code, and the project stands on its own."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from abm.config import CONFIG_KEYS

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
MODEL = (ROOT / "docs" / "model.md").read_text()


def test_readme_opens_with_the_two_commands():
    head = "\n".join(README.splitlines()[:8])
    assert "make demo" in head and "make test" in head


def test_the_model_document_specifies_every_configuration_key():
    missing = [k for k in CONFIG_KEYS if f"| `{k}` |" not in MODEL]
    assert not missing, f"docs/model.md §14 lacks config keys {missing}"


def test_every_make_target_is_in_the_readme():
    makefile = (ROOT / "Makefile").read_text()
    targets = [line.split(":")[0] for line in makefile.splitlines() if "## " in line
               and not line.startswith("\t") and ":" in line]
    assert targets
    missing = [t for t in targets if t != "clean" and f"make {t}" not in README]
    assert not missing, missing


def _tracked_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return [ROOT / line for line in out.splitlines() if (ROOT / line).is_file()]


def test_no_file_refers_to_a_path_outside_the_repository():
    outside = re.compile(r"\.\./shared|/work/shared|(?<![\w/.])MODEL\.md")
    offenders = []
    for path in _tracked_files():
        if path.suffix in {".png", ".pdf", ".gif", ".duckdb", ".parquet"}:
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        for n, line in enumerate(text.splitlines(), 1):
            if outside.search(line) and path.name != "test_docs.py":
                offenders.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()[:80]}")
    assert not offenders, "\n".join(offenders[:40])


def test_every_cited_section_of_the_model_document_exists():
    sections = set(re.findall(r"^#{2,3} (§\d+(?:\.\d+)?)", MODEL, flags=re.M))
    missing = []
    for path in _tracked_files():
        if path.suffix not in {".py", ".sql", ".yaml", ".md", ".ipynb"}:
            continue
        for cited in re.findall(r"docs/model\.md (§\d+(?:\.\d+)?)", path.read_text()):
            if cited not in sections:
                missing.append(f"{path.relative_to(ROOT)} cites {cited}")
    assert not missing, "\n".join(missing)


def test_the_readme_is_a_users_guide_of_under_250_lines_with_no_measured_numbers():
    assert len(README.splitlines()) < 250
    # measured results live in generated documents, never typed into the README
    assert not re.search(r"\d+(\.\d+)? ?% (of|split|at consensus)|\d+ min \d+ s", README)

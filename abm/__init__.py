"""A SimPy discrete-event simulator of a foraging robot swarm that names its food sources."""

from __future__ import annotations

import ast
import hashlib
from pathlib import Path

__version__ = "0.1.0"


# Modules that cannot change what a run produces (command line, benchmark, baseline,
# provenance, sweep driver, store): editing them must not make every stored run look like
# another engine's.
# The data-only packages configs/ and sql/ sit inside abm/ once installed (a wheel): their
# marker files are not engine either, so a wheel's fingerprint is the checkout's.
NOT_ENGINE = frozenset({"__init__.py", "baseline.py", "bench.py", "bench_scale.py",
                        "bench_stepped.py", "cli.py", "perf_report.py", "provenance.py",
                        "store.py", "sweep.py", "configs/__init__.py", "sql/__init__.py"})


def _without_docstrings(tree: ast.AST) -> ast.AST:
    """The tree with every module, class and function docstring removed."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                node.body = body[1:] or [ast.Pass()]
    return tree


def module_behaviour(source: str) -> str:
    """What of a module's source can change behaviour: its syntax tree without docstrings,
    comments, formatting or line numbers."""
    return ast.dump(_without_docstrings(ast.parse(source)), include_attributes=False)


def _fingerprint(root: Path = Path(__file__).parent) -> str:
    """A short hash of the engine (every module of ``root`` that decides what a run
    produces), by syntax tree: runs record which engine made them, and a comment, a
    docstring or a reformatting leaves the fingerprint, and so the stored runs, valid."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        if path.relative_to(root).as_posix() in NOT_ENGINE:
            continue
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(module_behaviour(path.read_text()).encode())
    return digest.hexdigest()[:12]


CODE_VERSION = _fingerprint()

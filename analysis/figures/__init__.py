"""The paper's figures, each a function of a query result (never of simulator objects)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from abm.store import Store  # noqa: E402
from analysis.figures import category, naming, nss, topology  # noqa: E402

FIGURES: dict[str, Callable[[Store, Path], list[Path]]] = {
    "nss_end": nss.draw_nss_end,
    "cv": naming.draw_cv,
    "cvSpread": naming.draw_cv_spread,
    "disco": naming.draw_disco,
    "S1": naming.draw_s1,
    "S2": naming.draw_s2,
    "S3": naming.draw_s3,
    "neigh": topology.draw_neigh,
    "xChange": topology.draw_xchange,
    "S4": topology.draw_s4,
    "catEvo": category.draw_cat_evo,
    "catBox": category.draw_cat_box,
    "S6": category.draw_s6,
}


def draw(name: str, store: Store, out: Path) -> list[Path]:
    """Draw figure ``name`` from ``store`` into ``out``; returns the files written."""
    out.mkdir(parents=True, exist_ok=True)
    return FIGURES[name](store, out)

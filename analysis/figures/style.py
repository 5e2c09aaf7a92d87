"""Shared look of the figures and how they are saved."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import seaborn as sns

CLASS_COLOURS = {"OO": "#1b9e77", "OX": "#7570b3", "XO": "#e6ab02", "XX": "#d95f02"}


def setup() -> None:
    sns.set_theme(style="whitegrid", context="paper", font_scale=1.1)


def condition_name(p_sigma: float) -> str:
    """'strong' / 'weak' for the paper's two conditions, else the value itself."""
    return {0.7: "strong", 0.1: "weak"}.get(round(p_sigma, 6), f"P_sigma={p_sigma:g}")


def condition_label(p_rho: float, p_sigma: float) -> str:
    name = condition_name(p_sigma)
    head = f"{name} cross-inhibition\n" if name in ("strong", "weak") else ""
    return f"{head}$P_\\rho$={p_rho:g}, $P_\\sigma$={p_sigma:g}"


def save(fig, out: Path, name: str) -> list[Path]:
    """Save ``fig`` as PNG and PDF; returns both paths."""
    paths = [out / f"{name}.png", out / f"{name}.pdf"]
    fig.savefig(paths[0], dpi=150, bbox_inches="tight")
    fig.savefig(paths[1], bbox_inches="tight")
    plt.close(fig)
    return paths

"""A mean-field model of the foraging dynamics, with its rates measured from the simulator.

Rate equations (docs/model.md §4, "The mean-field model") for the committed populations
``A``, ``B`` and the uncommitted ``U = N - A - B`` of two symmetric sources::

    dA/dt = (gamma / 2) U + rho U A / N - sigma A B / N
    dB/dt = (gamma / 2) U + rho U B / N - sigma A B / N

``gamma``: discoveries per uncommitted robot-second (both sources together); ``rho``:
recruitments per uncommitted robot-second per committed share of the swarm; ``sigma``:
cross-inhibitions per committed robot-second per other-source share of the swarm. Each is
measured from the runs' own events as events over exposure, with the exposures integrated
exactly from the piecewise-constant counts that ``commitment_events`` gives::

    gamma = discoveries / int U dt,  rho = recruitments / int U (A + B) / N dt,
    sigma = inhibitions / int 2 A B / N dt            (over t_warmup .. t_end)

so that segregation in the nest (fewer A-B reads than the global shares give) shows as a
smaller ``sigma``. The difference ``D = A - B`` obeys ``dD/dt = rho U D / N`` exactly: the
symmetric state is always unstable, at the rate ``lambda = rho u*`` where ``u* = U* / N``
is the uncommitted share of the symmetric equilibrium, the root in (0, 1) of
``gamma u + rho u (1 - u) = sigma (1 - u)^2 / 2``. Two conditions that differ only in
``sigma`` therefore have decision times in the ratio ``u*_strong / u*_weak`` near the
symmetric state, which tends to ``sigma_strong / sigma_weak`` only when ``u*`` is small
in both (``sigma << gamma + rho``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from scipy import optimize, stats
from scipy.integrate import solve_ivp

DECIDED = 0.96   # P_O >= 96 % of N: the decision (48 of 50 robots)

if TYPE_CHECKING:
    from abm.store import Store


@dataclass(frozen=True)
class Rates:
    """Per-robot rates (1/s) of the rate equations, and the swarm size."""

    gamma: float
    rho: float
    sigma: float
    n: float = 50.0


def exposures(events: pd.DataFrame, n_robots: int, t_from: float, t_to: float) -> dict:
    """One run's event counts and exposures over [t_from, t_to] from its commitment events
    (columns t, old_state, new_state, cause; every robot uncommitted at t = 0)."""
    e = events.sort_values("t", kind="stable")
    da = (e.new_state == "A").astype(int) - (e.old_state == "A").astype(int)
    db = (e.new_state == "B").astype(int) - (e.old_state == "B").astype(int)
    a = np.concatenate([[0], np.cumsum(da.to_numpy())])
    b = np.concatenate([[0], np.cumsum(db.to_numpy())])
    edges = np.concatenate([[0.0], e.t.to_numpy(dtype=float), [math.inf]])
    lo = np.clip(edges[:-1], t_from, t_to)
    hi = np.clip(edges[1:], t_from, t_to)
    dt = np.maximum(hi - lo, 0.0)
    u = n_robots - a - b
    inside = (e.t >= t_from) & (e.t <= t_to)
    cause = e.cause[inside]
    return {
        "discoveries": int((cause == "discovery").sum()),
        "recruitments": int((cause == "recruitment").sum()),
        "inhibitions": int((cause == "cross_inhibition").sum()),
        "u_s": float((u * dt).sum()),
        "ua_s": float((u * (a + b) / n_robots * dt).sum()),
        "ab_s": float((2 * a * b / n_robots * dt).sum()),
    }


def run_exposures(store: Store, run_ids: Sequence[str]) -> pd.DataFrame:
    """``exposures`` of each run (t_warmup to t_end), with its p_sigma and n_robots."""
    if not len(run_ids):
        return pd.DataFrame()
    quoted = ", ".join("'" + str(r) + "'" for r in run_ids)
    runs = store.query(f"SELECT run_id, p_sigma, n_robots, t_warmup, t_end FROM runs "
                       f"WHERE run_id IN ({quoted})")
    events = store.query(f"SELECT run_id, t, old_state, new_state, cause FROM "
                         f"commitment_events WHERE run_id IN ({quoted})")
    groups = dict(tuple(events.groupby("run_id")))
    rows = []
    for r in runs.itertuples(index=False):
        ev = groups.get(r.run_id, events.iloc[:0])
        rows.append({"run_id": r.run_id, "p_sigma": r.p_sigma, "n_robots": r.n_robots,
                     **exposures(ev, int(r.n_robots), float(r.t_warmup), float(r.t_end))})
    return pd.DataFrame(rows)


def poisson_rate(events: float, exposure: float, level: float = 0.95
                 ) -> tuple[float, float, float]:
    """Events per unit exposure with the exact (Garwood) Poisson interval."""
    if exposure <= 0:
        return math.nan, math.nan, math.nan
    a = 1 - level
    lo = 0.0 if events == 0 else stats.chi2.ppf(a / 2, 2 * events) / 2
    hi = stats.chi2.ppf(1 - a / 2, 2 * events + 2) / 2
    return events / exposure, lo / exposure, hi / exposure


def measured_rates(exp: pd.DataFrame) -> dict[str, tuple[float, float, float]]:
    """gamma, rho, sigma with Poisson intervals, pooled over the runs of ``exp``."""
    s = exp[["discoveries", "recruitments", "inhibitions", "u_s", "ua_s", "ab_s"]].sum()
    return {"gamma": poisson_rate(s.discoveries, s.u_s),
            "rho": poisson_rate(s.recruitments, s.ua_s),
            "sigma": poisson_rate(s.inhibitions, s.ab_s)}


# ---------------------------------------------------------------------------------------
# the equations
# ---------------------------------------------------------------------------------------
def rhs(t: float, y: np.ndarray, r: Rates) -> list[float]:
    a, b = y
    u = r.n - a - b
    return [r.gamma / 2 * u + r.rho * u * a / r.n - r.sigma * a * b / r.n,
            r.gamma / 2 * u + r.rho * u * b / r.n - r.sigma * a * b / r.n]


def solve(r: Rates, t_end: float, y0: tuple[float, float] = (0.0, 0.0),
          t_eval: Sequence[float] | None = None):
    """scipy's solve_ivp (LSODA) of the rate equations from (A, B) = ``y0``."""
    return solve_ivp(rhs, (0.0, t_end), list(y0), args=(r,), method="LSODA", t_eval=t_eval,
                     rtol=1e-8, atol=1e-10)


def decision_time(r: Rates, asymmetry: float = 1.0, t_end: float = 1e7,
                  decided: float = DECIDED) -> float:
    """Time from the end of the warm-up until max(A, B) >= decided N, starting from
    (A, B) = (asymmetry, 0): one robot's worth of asymmetry, the first discovery. inf when
    it is not reached by ``t_end``."""
    if not all(math.isfinite(v) for v in (r.gamma, r.rho, r.sigma)):
        return math.nan

    def event(t, y, r):
        return max(y) - decided * r.n

    event.terminal = True
    sol = solve_ivp(rhs, (0.0, t_end), [asymmetry, 0.0], args=(r,), method="LSODA",
                    events=event, rtol=1e-8, atol=1e-10)
    return float(sol.t_events[0][0]) if len(sol.t_events[0]) else math.inf


def symmetric_uncommitted(r: Rates) -> float:
    """u* = U*/N at the symmetric equilibrium: the root in (0, 1] of
    gamma u + rho u (1 - u) - sigma (1 - u)^2 / 2."""
    def h(u: float) -> float:  # the equation divided by (1 - u): one root in (0, 1)
        return r.gamma * u / (1 - u) + r.rho * u - r.sigma * (1 - u) / 2

    if not all(math.isfinite(v) for v in (r.gamma, r.rho, r.sigma)):
        return math.nan
    if r.sigma <= 0:
        return 0.0
    if r.gamma + r.rho <= 0:
        return 1.0
    return float(optimize.brentq(h, 0.0, 1.0 - 1e-12, xtol=1e-15))


def instability_rate(r: Rates) -> float:
    """The growth rate of A - B at the symmetric equilibrium: rho u*."""
    return r.rho * symmetric_uncommitted(r)


def ratio_for(recruit_over_sigma: float, sigma_ratio: float = 7.0,
              discovery_over_sigma: float = 0.0) -> float:
    """The weak/strong ratio of instability rates when (gamma + rho) is
    ``recruit_over_sigma`` times the strong sigma and the weak sigma is
    ``1 / sigma_ratio`` of it."""
    strong = Rates(discovery_over_sigma, recruit_over_sigma, 1.0)
    weak = Rates(discovery_over_sigma, recruit_over_sigma, 1.0 / sigma_ratio)
    return instability_rate(strong) / instability_rate(weak)


def needed_recruit_over_sigma(target: float, sigma_ratio: float = 7.0) -> float:
    """The smallest rho / sigma_strong (no discovery) at which the ratio of instability
    rates reaches ``target`` (< sigma_ratio)."""
    return float(optimize.brentq(lambda x: ratio_for(x, sigma_ratio) - target, 1e-6, 1e6))

"""P_Sigma(|N| = n) (docs/model.md §8): exact SQL over contact intervals, against sampling."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from abm.config import default_config
from abm.simulation import run
from abm.store import Store, read_sql_file
from analysis.trajectories import positions_of

T_FROM, T_TO = 400.0, 1200.0


def sampled_distribution(seg: pd.DataFrame, states: np.ndarray, t_from: float = T_FROM,
                         t_to: float = T_TO) -> pd.DataFrame:
    """Neighbour counts of every robot at every control step of the window."""
    times = np.arange(t_from, t_to, 0.1) + 0.05
    xy = np.array([positions_of(seg, r, times) for r in range(len(states))])  # (n, 2, t)
    d2 = (xy[:, None, 0] - xy[None, :, 0]) ** 2 + (xy[:, None, 1] - xy[None, :, 1]) ** 2
    near = d2 < 0.2**2
    near[np.arange(len(states)), np.arange(len(states))] = False
    same = states[:, None] == states[None, :]
    counts = {"all": near.sum(axis=1), "same": (near & same[..., None]).sum(axis=1),
              "other": (near & ~same[..., None]).sum(axis=1)}
    rows = []
    for kind, c in counts.items():
        values, freq = np.unique(c, return_counts=True)
        rows += [(kind, int(v), f / c.size) for v, f in zip(values, freq, strict=True)]
    return pd.DataFrame(rows, columns=["kind", "n", "sampled"])


@pytest.mark.parametrize("overrides,states", [
    ({"locked": "committed", "locked_p": 18}, np.where(np.arange(50) < 18, 1, 2)),
    ({"locked": "exploring"}, np.zeros(50, dtype=int)),
])
def test_neighbourhood_distribution_matches_per_step_sampling(tmp_path, overrides, states):
    cfg = default_config().replace(t_max=T_TO, record_contacts=True, record_trajectories=True,
                                   **overrides)
    result = run(cfg, 2)
    with Store(tmp_path / "n.duckdb") as store:
        store.write_run(result.tables)
        exact = store.query(read_sql_file("neighbourhood.sql"),
                            {"t_from": T_FROM, "t_to": T_TO})
    assert exact.groupby("kind").probability.sum().to_numpy() == pytest.approx(1.0)
    sampled = sampled_distribution(result.tables["segments"].to_pandas(), states)
    both = exact.merge(sampled, on=["kind", "n"], how="outer").fillna(0.0)
    assert (both.probability - both.sampled).abs().max() < 0.01
    # the distribution is not trivial: robots do meet
    assert exact[(exact.kind == "all") & (exact.n == 0)].probability.iloc[0] < 0.9


def test_neighbourhood_summary_of_a_hand_made_distribution():
    from analysis.figures.topology import neighbourhood_summary

    cond = ("committed", 3, "uniform")
    rows = [cond + r for r in [("other", 0, 0.9), ("other", 1, 0.1), ("same", 2, 0.5),
                               ("same", 6, 0.5), ("all", 2, 0.4), ("all", 5, 0.6)]]
    data = pd.DataFrame(rows, columns=["locked", "locked_p", "visit", "kind", "n", "probability"])
    row = neighbourhood_summary(data).iloc[0]
    assert row.p_no_other == pytest.approx(0.9)
    assert row.mean_same == pytest.approx(4.0)
    assert row.mean_all == pytest.approx(3.8)
    assert row.p_5_or_more == pytest.approx(0.6)
    assert row.p_5_or_more_same == pytest.approx(0.5)


def test_blocks_of_several_runs_match_per_step_sampling_and_pool_to_the_window(tmp_path):
    """sql/neighbourhood_blocks.sql over two runs in one database: each run's blocks match
    sampling at every control step of the block, and the blocks pooled over runs and
    blocks are neighbourhood.sql's distribution of the whole window (both queries sort all
    robots of all runs in one ordering, so the runs' edges are tested here)."""
    blocks = 4
    cfg = default_config().replace(t_max=T_TO, record_contacts=True, record_trajectories=True,
                                   locked="committed", locked_p=18)
    states = np.where(np.arange(50) < 18, 1, 2)
    results = {seed: run(cfg, seed) for seed in (2, 3)}
    with Store(tmp_path / "b.duckdb") as store:
        for result in results.values():
            store.write_run(result.tables)
        exact = store.query(read_sql_file("neighbourhood_blocks.sql"),
                            {"t_from": T_FROM, "t_to": T_TO, "blocks": blocks})
        window = store.query(read_sql_file("neighbourhood.sql"),
                             {"t_from": T_FROM, "t_to": T_TO})
    assert exact.run_id.nunique() == 2
    assert sorted(exact.block.unique()) == list(range(blocks))
    width = (T_TO - T_FROM) / blocks
    for result in results.values():
        run_id = result.tables["runs"].column("run_id")[0].as_py()
        seg = result.tables["segments"].to_pandas()
        for block in range(blocks):
            mine = exact[(exact.run_id == run_id) & (exact.block == block)]
            assert mine.groupby("kind").probability.sum().to_numpy() == pytest.approx(1.0)
            t0 = T_FROM + block * width
            sampled = sampled_distribution(seg, states, t0, t0 + width)
            both = mine.merge(sampled, on=["kind", "n"], how="outer").fillna(0.0)
            assert (both.probability - both.sampled).abs().max() < 0.015
    pooled = (exact.groupby(["kind", "n"]).probability.sum() / (2 * blocks)).rename("pooled")
    both = window.set_index(["kind", "n"]).join(pooled, how="outer").fillna(0.0)
    assert (both.probability - both.pooled).abs().max() < 1e-9
    assert len(both) > 10  # robots meet: the distributions are not a single point

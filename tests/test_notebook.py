"""The analysis notebook runs end to end (nbclient) on a small database."""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from abm.config import build_experiment
from abm.store import Store
from abm.sweep import sweep
from analysis import networks

NOTEBOOK = Path(__file__).resolve().parent.parent / "analysis" / "notebooks" / \
    "interaction_network.ipynb"


@pytest.fixture(scope="module")
def small_db(tmp_path_factory):
    db = tmp_path_factory.mktemp("nb") / "nb.duckdb"
    exp = build_experiment({"experiment": "nb", "t_max": 3000.0, "p_s": 0.002,
                            "record_contacts": True,
                            "grid": {"game": ["classic", "spatial"], "p_sigma": [0.7, 0.1]}},
                           "nb", seeds=2)
    sweep(exp.run_specs(), db, workers=2, progress=False)
    return db


def test_the_interaction_network_notebook_executes_without_error(small_db, monkeypatch):
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    monkeypatch.setenv("ABM_DB", str(small_db))
    client = NotebookClient(notebook, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(NOTEBOOK.parent.parent.parent)}})
    client.execute()  # raises CellExecutionError on any failing cell
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert sum(o.get("output_type") == "display_data" for o in outputs) >= 3  # figures drawn
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert text.splitlines()[0] == str(small_db)  # it read the database it was given
    # the numbers it prints are those of that database's first converged run with contacts
    with Store(small_db, read_only=True) as store:
        first = store.query(
            "SELECT run_id FROM runs WHERE converged AND record_contacts AND w_e IS NOT NULL "
            "ORDER BY p_sigma, seed LIMIT 1").run_id[0]
        graph = networks.contact_graph(store, first)
    assert f"'run_id': '{first}'" in text
    printed = re.search(r"modularity by commitment: (\S+)", text).group(1)
    assert float(printed) == pytest.approx(networks.modularity_by_state(graph))
    share = re.search(r"share of A-B contact time: (\S+)", text).group(1)
    assert float(share) == pytest.approx(networks.between_share(graph))

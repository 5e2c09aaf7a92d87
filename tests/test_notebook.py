"""The analysis notebook runs end to end (nbclient) on a small database."""

from __future__ import annotations

import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from abm.config import build_experiment
from abm.sweep import sweep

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
    assert any(o.get("output_type") == "display_data" for o in outputs)  # figures were drawn
    assert os.environ["ABM_DB"] == str(small_db)

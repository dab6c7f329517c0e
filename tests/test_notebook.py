"""The notebook tour (examples/tour.py, jupytext percent format, and its tour.ipynb) runs top to
bottom in a Jupyter kernel, and its figure cells show images."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SOURCE = EXAMPLES / "tour.py"
NOTEBOOK = EXAMPLES / "tour.ipynb"
CELL_TIMEOUT_S = 300
#: calls whose cell must show a figure (image/png output)
FIGURE_CALLS = ("plot_cascade_snapshots(", "plot_phase_diagram(", "imshow(")


def need(*modules: str) -> None:
    """Skip unless the modules are importable (the 'test' extra installs them)."""
    missing = [name for name in modules if importlib.util.find_spec(name) is None]
    if missing:
        pytest.skip(f"the notebook tests need {', '.join(missing)} (pip install jupytext nbclient "
                    "nbformat ipykernel)")


def code_cells(notebook) -> list:
    """The code cells of a notebook."""
    return [cell for cell in notebook.cells if cell.cell_type == "code"]


def test_committed_notebook_matches_its_source():
    need("jupytext", "nbformat")
    import jupytext
    import nbformat

    source = jupytext.read(SOURCE)
    committed = nbformat.read(NOTEBOOK, as_version=4)
    assert [(c.cell_type, c.source) for c in committed.cells] == \
        [(c.cell_type, c.source) for c in source.cells], \
        "examples/tour.ipynb is out of date: jupytext --to ipynb examples/tour.py"
    assert not any(cell.get("outputs") for cell in committed.cells)


@pytest.mark.slow  # a Jupyter kernel runs the whole tour (7 s); the py/ipynb match stays in the default set
def test_tour_runs_top_to_bottom_with_figures(tmp_path):
    need("jupytext", "nbclient", "nbformat", "ipykernel")
    import jupytext
    from nbclient import NotebookClient

    notebook = jupytext.read(SOURCE)
    client = NotebookClient(notebook, timeout=CELL_TIMEOUT_S, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError on the first cell that fails
    cells = code_cells(notebook)
    errors = [out for cell in cells for out in cell.outputs if out.output_type == "error"]
    assert errors == []
    text = "".join(out.get("text", "") for cell in cells for out in cell.outputs)
    assert "CascadeResult(" in text and "C = " in text
    for call in FIGURE_CALLS:
        cell = next(c for c in cells if call in c.source)
        assert any("image/png" in out.get("data", {}) for out in cell.outputs), f"no figure from {call}"

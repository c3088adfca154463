"""docs/tutorial.ipynb runs from top to bottom (nbclient, a fresh kernel of this Python)."""

import pathlib

import nbclient  # the [test] extra: nbclient, nbformat, ipykernel
import nbformat

NOTEBOOK = pathlib.Path(__file__).resolve().parent.parent / "docs" / "tutorial.ipynb"


def test_tutorial_notebook_runs(tmp_path):
    """Every cell runs without an error; the run completes, the figure is drawn inline, the recording saved."""
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(
        notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    outputs = [out for cell in notebook.cells if cell.cell_type == "code" for out in cell.get("outputs", [])]
    text = "".join(out.get("text", "") for out in outputs if out.get("output_type") == "stream")
    assert "completed: 2.0 s simulated" in text
    assert any("image/png" in out.get("data", {}) for out in outputs)  # the force and alignment figure
    assert (tmp_path / "meshcat.html").stat().st_size > 100_000
    assert not any(out.get("output_type") == "error" for out in outputs)

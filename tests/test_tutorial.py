"""docs/tutorial.ipynb runs from top to bottom (nbclient, a fresh kernel of this Python), writing only into a
temporary folder."""

import html
import pathlib
import re

import nbclient  # the [test] extra: nbclient, nbformat, ipykernel
import nbformat

DOCS = pathlib.Path(__file__).resolve().parent.parent / "docs"
NOTEBOOK = DOCS / "tutorial.ipynb"


def test_tutorial_notebook_runs(tmp_path, monkeypatch):
    """Every cell runs without an error; the run completes, the figure is drawn inline, the recording saved into a
    new temporary folder (TMPDIR here) and shown in the page; nothing is written beside the notebook."""
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    cwd, temporary = tmp_path / "cwd", tmp_path / "tmp"
    cwd.mkdir()
    temporary.mkdir()
    monkeypatch.setenv("TMPDIR", str(temporary))  # the kernel's tempfile folder
    docs_before = sorted(DOCS.rglob("*"))
    nbclient.NotebookClient(
        notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(cwd)}}
    ).execute()
    outputs = [out for cell in notebook.cells if cell.cell_type == "code" for out in cell.get("outputs", [])]
    text = "".join(out.get("text", "") for out in outputs if out.get("output_type") == "stream")
    assert "completed: 2.0 s simulated" in text
    assert any("image/png" in out.get("data", {}) for out in outputs)  # the force and alignment figure
    saved = pathlib.Path(re.search(r"saved (\S+meshcat\.html)", text).group(1))
    assert saved.parent.parent == temporary and saved.stat().st_size > 100_000
    pages = [out["data"]["text/html"] for out in outputs if "text/html" in out.get("data", {})]
    assert pages == [f'<iframe srcdoc="{html.escape(saved.read_text())}" width="100%" height="450"></iframe>']
    assert not any(out.get("output_type") == "error" for out in outputs)
    assert list(cwd.iterdir()) == [] and sorted(DOCS.rglob("*")) == docs_before

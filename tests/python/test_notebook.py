"""The example notebook (examples/python/quickstart.ipynb) executes from top to bottom
in a fresh kernel (nbclient + ipykernel), so the example cannot rot; the executed copy,
with its plots, is saved beside the test output."""

from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[2]


def test_quickstart_notebook_executes(tmp_path):
    src = ROOT / "examples" / "python" / "quickstart.ipynb"
    nb = nbformat.read(src, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), (
        "commit the notebook without outputs"
    )
    NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(src.parent)}}
    ).execute()
    images = sum(
        1
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if "image/png" in o.get("data", {})
    )
    assert images >= 4, f"{images} plots"
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors
    nbformat.write(nb, tmp_path / "quickstart.executed.ipynb")

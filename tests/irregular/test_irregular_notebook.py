"""examples/irregular.ipynb runs top to bottom, the hand-drawn plan's cell included."""
import pathlib

import nbformat
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_notebook_executes():
    nb = nbformat.read(ROOT / "examples" / "irregular.ipynb", as_version=4)
    NotebookClient(nb, timeout=240, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT / "examples")}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs)
    assert "line drawing: True" in text
    assert "sketch - 5 rooms" in text
    assert "ok - topology error on the returned outlines: 0" in text
    assert text.count("through a drawn door 0.9") + text.count("through a drawn door 1.0") == 4

"""examples/masonry.ipynb runs top to bottom."""
import os

import nbformat
from nbclient import NotebookClient

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_notebook_executes():
    nb = nbformat.read(os.path.join(ROOT, "examples", "masonry.ipynb"), as_version=4)
    NotebookClient(nb, timeout=180, resources={"metadata": {"path": os.path.join(ROOT, "examples")}}).execute()
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    assert "feasible: False" in text and "unconstrained  feasible" in text
    assert "arch t/R 0.103 stands: False" in text and "arch t/R 0.107 stands: True" in text
    assert "18.4" in text and "toppling" in text and "Needs tension at" in text

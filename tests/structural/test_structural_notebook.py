"""examples/structure.ipynb runs top to bottom without errors and shows its drawings."""
import nbformat
from nbclient import NotebookClient

from structural_helpers import ROOT


def test_structure_notebook_executes():
    nb = nbformat.read(ROOT / "examples" / "structure.ipynb", as_version=4)
    NotebookClient(nb, timeout=180, kernel_name="python3", resources={"metadata": {"path": str(ROOT / "examples")}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    assert sum("image/svg+xml" in o.get("data", {}) for o in outputs) >= 5
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "sum 40.0 = 40.0" in text and "stable after" in text

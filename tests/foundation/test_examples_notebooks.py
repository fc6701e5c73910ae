"""Every teaching notebook in examples/ runs top to bottom.

Some notebooks have their own test beside their tool's tests (tests/<area>/test_*_notebook.py),
which checks what the notebook prints as well. This module finds the notebooks that no other
test names and executes each of them here, so that a notebook added to examples/ is run by the
suite from the day it lands. A notebook fails if any cell raises.
"""
import pathlib

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted(p.relative_to(ROOT / "examples").as_posix() for p in (ROOT / "examples").rglob("*.ipynb")
                   if ".ipynb_checkpoints" not in p.parts)

# what a notebook run here must print besides running without an error (the lesson's point)
EXPECTED = {
    "precast.ipynb": ("missing connections:", "gap cells 0 overlap cells 0", "refused: the move would shrink",
                      "moved: ", "2 levels,"),
}


def _named_elsewhere() -> set[str]:
    """Notebooks whose file name another test module mentions (those tests execute them)."""
    here = pathlib.Path(__file__).resolve()
    text = "\n".join(p.read_text(errors="replace") for p in (ROOT / "tests").rglob("*.py") if p.resolve() != here)
    return {nb for nb in NOTEBOOKS if pathlib.PurePosixPath(nb).name in text}


UNTESTED = [nb for nb in NOTEBOOKS if nb not in _named_elsewhere()]


def test_every_notebook_in_examples_is_executed_by_a_test():
    """The notebooks run here and those named by other tests together are every notebook."""
    assert NOTEBOOKS, "examples/ holds no notebook"
    assert set(UNTESTED) | _named_elsewhere() == set(NOTEBOOKS)
    assert set(EXPECTED) <= set(NOTEBOOKS), "EXPECTED names a notebook that is gone"


@pytest.mark.parametrize("notebook", UNTESTED or ["(none left: every notebook has its own test)"])
def test_notebook_runs_top_to_bottom(notebook):
    if notebook not in NOTEBOOKS:       # every notebook is executed by its own tool's test
        assert not UNTESTED
        return
    path = ROOT / "examples" / notebook
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=240, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}})
    try:
        client.execute()
    except Exception as exc:   # nbclient's CellExecutionError carries the cell and the traceback
        pytest.fail(f"{notebook} failed: {exc}")
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    errors = [o for o in outputs if o.output_type == "error"]
    assert not errors, f"{notebook}: {errors[0].get('ename')}: {errors[0].get('evalue')}"
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "Traceback" not in text
    for needle in EXPECTED.get(notebook, ()):
        assert needle in text, f"{notebook} no longer prints {needle!r}"

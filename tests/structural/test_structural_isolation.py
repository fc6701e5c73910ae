"""The solver imports no widget libraries and never prints."""
import subprocess
import sys

from structural_helpers import ROOT


def test_solver_imports_no_widgets():
    code = ("import sys, lib.solvers.structural as s; "
            "bad = [m for m in ('ipywidgets', 'ipycanvas', 'IPython', 'traitlets') if m in sys.modules]; "
            "print(bad)")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert p.stdout.strip() == "[]", p.stderr


def test_solver_modules_do_not_print():
    for path in (ROOT / "lib" / "solvers" / "structural").glob("*.py"):
        if path.name == "__main__.py":
            continue
        assert "print(" not in path.read_text(), path.name

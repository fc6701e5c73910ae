"""The solver package imports no widget code and never prints (DESIGN.md, STYLE.md §3)."""
import ast
import pathlib
import subprocess
import sys

PKG = pathlib.Path(__file__).resolve().parents[2] / "lib" / "solvers" / "irregular"


def test_no_widget_modules_are_imported():
    code = ("import sys, lib.solvers.irregular, lib.solvers.irregular.__main__; "
            "bad = [m for m in ('ipywidgets', 'ipycanvas', 'IPython', 'traitlets') if m in sys.modules]; "
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], cwd=PKG.parents[2], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_only_the_command_line_prints():
    offenders = []
    for path in PKG.glob("*.py"):
        if path.name == "__main__.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print":
                offenders.append(f"{path.name}:{node.lineno}")
    assert offenders == []

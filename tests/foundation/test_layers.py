"""Layers of DESIGN.md: lib/model and lib/solvers import no UI package, even indirectly."""
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
UI = ("ipywidgets", "ipycanvas", "IPython", "traitlets")
PURE = ["lib/model", "lib/solvers", "lib/views", "lib/exchange", "lib/explore"]


def pure_modules():
    mods = []
    for entry in PURE:
        p = ROOT / entry
        files = [p] if p.is_file() else sorted(p.rglob("*.py")) if p.exists() else []
        for f in files:
            rel = f.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if parts[-1] != "__main__":
                mods.append(".".join(parts))
    return mods


def test_pure_layers_do_not_import_ui_packages_at_runtime():
    mods = pure_modules()
    assert "lib.model" in mods
    code = ("import sys, importlib\n"
            f"for m in {mods!r}: importlib.import_module(m)\n"
            f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {UI!r})\n"
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "", f"UI packages pulled in by the pure layers: {out.stdout.strip()}"


def test_pure_layers_have_no_ui_import_statements_or_prints():
    pattern = re.compile(r"^\s*(import|from)\s+(" + "|".join(UI) + r")\b", re.M)
    for entry in PURE:
        p = ROOT / entry
        for f in ([p] if p.is_file() else p.rglob("*.py") if p.exists() else []):
            src = f.read_text()
            assert not pattern.search(src), f"{f} imports a UI package"
            if f.name != "__main__.py":
                assert not re.search(r"^\s*print\(", src, re.M), f"{f} prints; only a CLI prints"

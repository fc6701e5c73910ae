"""Bad input gets one plain sentence naming the block; the CLI exits 2 without a traceback."""
import json
import os
import subprocess
import sys

import pytest

from lib.model import Assembly, Block
from lib.solvers.masonry import AssemblyError, analyze, optimize
from lib.solvers.masonry.generators import HEX_FACES, _assembly, box_block, t_shape

PY = sys.executable
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GROUND = box_block("g", (-2, -2, -1), (5, 5, 1), support=True)


def _with(block):
    return _assembly([GROUND, block], "bad")


def _box_vertices():
    return [list(v) for v in box_block("b", (0, 0, 0), (1, 1, 1)).vertices]


def test_non_planar_face():
    V = _box_vertices()
    V[6][2] += 0.3
    with pytest.raises(AssemblyError, match="block 'b'.*not planar"):
        analyze(_with(Block("b", tuple(map(tuple, V)), HEX_FACES)))


def test_inside_out_block():
    faces = tuple(tuple(reversed(f)) for f in HEX_FACES)
    with pytest.raises(AssemblyError, match="block 'b' is inside out"):
        analyze(_with(Block("b", box_block("b", (0, 0, 0), (1, 1, 1)).vertices, faces)))


def test_zero_volume_block():
    V = _box_vertices()
    for v in V:
        v[2] = 0.0
    with pytest.raises(AssemblyError, match="block 'b'"):
        analyze(_with(Block("b", tuple(map(tuple, V)), HEX_FACES)))


def test_non_convex_face():
    # a pentagonal prism whose bottom and top are dented
    bot = [(0, 0, 0), (2, 0, 0), (2, 2, 0), (1, 0.5, 0), (0, 2, 0)]
    top = [(x, y, 1.0) for x, y, _ in bot]
    faces = ((4, 3, 2, 1, 0), (5, 6, 7, 8, 9), (0, 1, 6, 5), (1, 2, 7, 6), (2, 3, 8, 7), (3, 4, 9, 8), (4, 0, 5, 9))
    with pytest.raises(AssemblyError, match="block 'p'.*not convex"):
        analyze(_with(Block("p", tuple(bot + top), faces)))


def test_no_support():
    a = t_shape()
    a = Assembly(tuple(Block(b.id, b.vertices, b.faces, False) for b in a.blocks))
    with pytest.raises(AssemblyError, match="no support"):
        analyze(a)


def test_block_without_contact():
    a = _assembly([GROUND, box_block("b", (0, 0, 0), (1, 1, 1)), box_block("float", (0, 0, 5), (1, 1, 1))], "x")
    with pytest.raises(AssemblyError, match="block 'float' touches no other block"):
        analyze(a)


def test_unknown_constraint_block():
    with pytest.raises(AssemblyError, match="--fix: no block with id 'nope'"):
        optimize(t_shape(bar_left_m=-2.0), fix=["nope"])


def test_no_equilibrium_without_tension_is_an_answer():
    r = analyze(t_shape(bar_left_m=-2.0))
    assert r.status == "optimal" and not r.feasible and r.infeasibility > 0


def _cli(*args):
    return subprocess.run([PY, "-m", "lib.solvers.masonry", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)


def test_cli_analyze_and_gradient(tmp_path):
    path = tmp_path / "t.json"
    path.write_text(t_shape(bar_left_m=-2.0).to_json())
    out = json.loads(_cli("analyze", str(path)).stdout)
    assert set(out) >= {"feasible", "infeasibility", "max_tension_kN", "interfaces", "blocks", "status", "seconds"}
    assert out["feasible"] is False
    g = json.loads(_cli("gradient", str(path)).stdout)
    assert len(g["gradient"]) == 2 and len(g["gradient"][1]) == 8 and len(g["gradient"][1][0]) == 3
    assert g["infeasibility"] == pytest.approx(out["infeasibility"], rel=1e-6)


def test_cli_make_and_optimize(tmp_path):
    r = _cli("make", "arch_on_columns")
    assert r.returncode == 0
    path = tmp_path / "a.json"
    path.write_text(r.stdout)
    o = _cli("optimize", str(path), "--max-iter", "6", "--time-limit", "60")
    d = json.loads(o.stdout)
    assert d["feasible"] and len(d["history"]) == d["iterations"] + 1
    Assembly.from_dict(d["assembly"])


@pytest.mark.parametrize("args,needle", [
    (("analyze", "/no/such/file.json"), "cannot read"),
    (("make", "pyramid"), "unknown model"),
    (("make", "torus", "--blocks", "7"), "expected blocks in"),
    (("frobnicate", "x"), "unknown verb"),
    (("make", "arch", "--n", "1.5"), "expected a whole number"),
    (("make", "arch", "--thickness-m", "-1"), "make arch: block"),
    (("make", "wall", "--brick-m", "3"), "cannot be set"),
])
def test_cli_bad_input_exits_2_with_one_line(args, needle):
    r = _cli(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.stderr


def test_cli_bad_document(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"schema": 1, "blocks": [{"id": "a", "vertices": [[0,0,NaN],[1,0,0],[0,1,0],[0,0,1]], '
                 '"faces": [[0,2,1],[0,1,3],[0,3,2],[1,2,3]]}]}')
    r = _cli("analyze", str(p))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "finite" in r.stderr


def test_solver_imports_no_widgets():
    code = ("import sys, lib.solvers.masonry, lib.solvers.masonry.generators, lib.solvers.masonry.reshape; "
            "bad = [m for m in ('ipywidgets', 'ipycanvas', 'IPython', 'traitlets') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([PY, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 0, r.stdout


def test_examples_load_and_round_trip():
    folder = os.path.join(ROOT, "examples", "assemblies")
    names = sorted(os.listdir(folder))
    assert len(names) >= 10
    for n in names:
        with open(os.path.join(folder, n)) as fh:
            a = Assembly.from_json(fh.read())
        assert Assembly.from_json(a.to_json()) == a

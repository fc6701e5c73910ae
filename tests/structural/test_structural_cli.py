"""The command line contract: ``python -m lib.solvers.structural check|optimize``."""
import json
import subprocess
import sys

import pytest

from structural_helpers import EXAMPLES, ROOT

D = next(p for p in EXAMPLES if p.stem == "14_building_D")
A = next(p for p in EXAMPLES if p.stem == "11_building_A")


def run(*args):
    return subprocess.run([sys.executable, "-m", "lib.solvers.structural", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_check_prints_the_contract():
    p = run("check", D)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert set(out) >= {"feasible", "violations", "levels", "seconds"}
    assert [lv["index"] for lv in out["levels"]] == [0, 1, 2, 3]
    lv = out["levels"][0]
    assert set(lv) >= {"index", "feasible", "columns", "beams", "slabs"}
    assert set(lv["columns"][0]) == {"id", "kind", "x", "y", "load_kN", "capacity_kN", "feasible"}
    assert set(lv["beams"][0]) == {"id", "kind", "x0", "y0", "x1", "y1", "load_kN", "capacity_kN", "feasible"}
    assert set(lv["slabs"][0]) == {"id", "rect", "load_kN"}
    assert {c["kind"] for lvl in out["levels"] for c in lvl["columns"]} <= {"fixed_wall", "variable_wall",
                                                                            "fixed_real", "variable_real"}
    assert {b["kind"] for lvl in out["levels"] for b in lvl["beams"]} <= {"wall", "real"}
    assert out["feasible"] is False and not all(lvl["feasible"] for lvl in out["levels"])


def test_optimize_prints_added_elements():
    p = run("optimize", A, "--time-limit", "30")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["feasible"] is True
    assert set(out["levels"][0]["added"]) == {"real_columns", "wall_columns", "real_beams"}
    from lib.model import Building
    stored = Building.from_dict(out["building"])             # the input with the added members
    assert len(stored.levels[0].columns) == out["levels"][0]["added"]["real_columns"] > 0
    assert len(stored.levels[0].beams) >= out["levels"][0]["added"]["real_beams"]
    g = run("optimize", A, "--global", "--time-limit", "30")
    assert json.loads(g.stdout)["mode"] == "global"


@pytest.mark.parametrize("content, needle", [
    ('{"schema": 1, "levels": []}', "levels"),
    ('{"schema": 1, "levels": [{"id": "L0", "height_m": 3, "boundary": [0, 0, 6, 4], '
     '"rooms": [{"id": "R", "rect": [5, 0, 9, 4]}]}]}', "outside"),
    ("not json", ""),
])
def test_bad_document_exits_2_with_one_line(tmp_path, content, needle):
    f = tmp_path / "bad.json"
    f.write_text(content)
    p = run("check", f)
    assert p.returncode == 2 and p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in p.stderr


def test_bad_arguments_exit_2(tmp_path):
    assert run("check", tmp_path / "missing.json").returncode == 2
    p = run("optimize", A, "--time-limit", "-1")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
    assert run("nonsense", A).returncode == 2

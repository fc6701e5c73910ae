"""The tilting table (issue 17 §2): textbook critical angles within 0.3°, modes, the command line."""
import json
import math
import subprocess
import sys

import pytest

from lib.model import Assembly
from lib.solvers.masonry import AssemblyError
from lib.solvers.masonry.generators import box_block
from lib.solvers.masonry.tilt import critical_tilt, stands

GROUND = box_block("ground", (-4, -4, -1), (8, 8, 1), support=True)


def _block(b, d, h, friction=0.7):
    return Assembly((GROUND, box_block("b", (0, 0, 0), (b, d, h))), friction=friction)


def test_a_slender_block_topples_at_atan_b_over_h():
    r = critical_tilt(_block(1, 1, 3), 0.0)
    assert r["critical_tilt_deg"] == pytest.approx(math.degrees(math.atan(1 / 3)), abs=0.3)
    assert r["mode"] == "toppling" and r["blocks"] == ["b"]
    assert r["critical_acceleration_g"] == pytest.approx(math.tan(math.radians(r["critical_tilt_deg"])))


def test_a_squat_block_slides_first_at_atan_mu():
    r = critical_tilt(_block(2, 1, 1, friction=0.3), 0.0)
    assert r["critical_tilt_deg"] == pytest.approx(math.degrees(math.atan(0.3)), abs=0.3)
    assert r["mode"] == "sliding"


def test_two_stacked_cubes_topple_as_one_at_atan_half():
    a = Assembly((GROUND, box_block("b", (0, 0, 0), (1, 1, 1)), box_block("c", (0, 0, 1), (1, 1, 1))))
    r = critical_tilt(a, 0.0)
    assert r["critical_tilt_deg"] == pytest.approx(math.degrees(math.atan(0.5)), abs=0.3)
    assert r["mode"] == "toppling" and sorted(r["blocks"]) == ["b", "c"]


def test_a_3_by_1_by_3_block_slides_toward_x_and_topples_toward_y():
    a = _block(3, 1, 3)
    rx, ry = critical_tilt(a, 0.0), critical_tilt(a, 90.0)
    assert rx["critical_tilt_deg"] == pytest.approx(math.degrees(math.atan(0.7)), abs=0.3)
    assert rx["mode"] == "sliding"
    assert ry["critical_tilt_deg"] == pytest.approx(math.degrees(math.atan(1 / 3)), abs=0.3)
    assert ry["mode"] == "toppling"
    # the bracket really brackets: stands just below, falls just above
    assert stands(a, ry["critical_tilt_deg"] - 0.2, 90.0) and not stands(a, ry["critical_tilt_deg"] + 0.2, 90.0)


def test_a_model_that_does_not_stand_upright_has_no_tilt():
    a = Assembly((GROUND, box_block("b", (3.7, 0, 0), (1, 1, 1))), friction=0.7)   # centroid off the ground
    with pytest.raises(AssemblyError, match="does not stand upright"):
        critical_tilt(a)


def test_command_line_prints_the_tilt_and_refuses_bad_input(tmp_path):
    path = tmp_path / "block.json"
    path.write_text(_block(1, 1, 3).to_json())
    out = subprocess.run([sys.executable, "-m", "lib.solvers.masonry", "tilt", str(path), "--azimuth", "90",
                          "--tolerance", "0.1"], capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert set(d) == {"critical_tilt_deg", "critical_acceleration_g", "azimuth_deg", "mode", "blocks", "seconds"}
    assert d["critical_tilt_deg"] == pytest.approx(18.43, abs=0.3) and d["azimuth_deg"] == 90.0
    bad = subprocess.run([sys.executable, "-m", "lib.solvers.masonry", "tilt", str(path), "--tolerance", "0"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "tolerance" in bad.stderr


def test_a_block_that_slides_just_before_it_would_topple_is_mixed():
    """μ = 0.7 slides at 34.99°; b/h = 0.72 would topple at 35.75°, within 1°: "mixed";
    b/h = 0.8 (38.66°) is plain sliding."""
    near = critical_tilt(_block(0.72, 1, 1.0), 0.0)
    assert near["critical_tilt_deg"] == pytest.approx(math.degrees(math.atan(0.7)), abs=0.3)
    assert near["mode"] == "mixed"
    assert critical_tilt(_block(0.8, 1, 1.0), 0.0)["mode"] == "sliding"

"""The tilting table (issue 17 §2): textbook critical angles within 0.3°, modes, the command line."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from lib.model import Assembly
from lib.solvers.masonry import AssemblyError
from lib.solvers.masonry.analysis import build
from lib.solvers.masonry.equilibrium import FEASIBLE_TENSION, least_tension
from lib.solvers.masonry.generators import box_block, cable_bridge, prism, semicircular_arch, t_shape
from lib.solvers.masonry.tilt import MAX_TILT_DEG, TiltCancelled, TiltTable, critical_tilt, stands, tilted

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


def _ramp(slope_deg, friction=0.7, along_m=2.0, thick_m=0.5):
    """A block ``along_m`` × ``thick_m`` resting on a ramp support rising toward +x by ``slope_deg``."""
    a = math.radians(slope_deg)
    t, n = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    ramp = prism("ramp", [(-3.0, -1.0), (3.0, -1.0), (3.0, -1.0 + 6.0 * math.tan(a))], -1.0, 2.0, support=True)
    foot = np.array([-1.0, -1.0 + 2.0 * math.tan(a)])          # on the ramp's top face
    corners = [foot, foot + along_m * t, foot + along_m * t + thick_m * n, foot + thick_m * n]
    block = prism("b", [tuple(map(float, c)) for c in corners], 0.0, 1.0)
    return Assembly((ramp, block), friction=friction)


def test_a_block_on_a_ramp_slides_down_at_atan_mu_less_the_slope_and_up_at_atan_mu_plus_it():
    """An inclined joint: gravity leaning down the 10° ramp (toward −x) needs atan(0.7) − 10°,
    leaning up it atan(0.7) + 10°; both by sliding."""
    a = _ramp(10.0)
    down, up = critical_tilt(a, 180.0), critical_tilt(a, 0.0)
    assert down["critical_tilt_deg"] == pytest.approx(math.degrees(math.atan(0.7)) - 10.0, abs=0.3)
    assert up["critical_tilt_deg"] == pytest.approx(math.degrees(math.atan(0.7)) + 10.0, abs=0.3)
    assert down["mode"] == up["mode"] == "sliding" and down["blocks"] == ["b"]


def _bisect_turned(assembly, azimuth_deg, tolerance_deg=0.05):
    """The reference: the model itself turned (``tilted``), its contacts found again at every
    angle, bisection on the least-tension LP of each turned model."""
    def ok(angle):
        s = build(tilted(assembly, angle, azimuth_deg))
        least, _ = least_tension(s)
        return least is not None and least <= FEASIBLE_TENSION * s.total_weight
    lo, hi = 0.0, MAX_TILT_DEG
    if ok(hi):
        return hi
    while hi - lo > tolerance_deg:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("model, azimuth", [(t_shape(), 0.0), (t_shape(), 90.0), (cable_bridge(both_edges=1), 0.0),
                                            (semicircular_arch(), 0.0), (semicircular_arch(), 90.0)])
def test_the_one_lp_angle_matches_bisection_on_the_turned_model(model, azimuth):
    """The angle from one LP on the model as it is (gravity turned) against bisection on the
    model turned under upright gravity, contacts found anew each time: within both tolerances.
    The bridge's twelve cables carry their own weight, which leans with gravity.

    Not the bridge toward +y: its decks slide on vertical joints whose friction pyramid
    (axes from the global frame, ``interfaces.tangent_frame``) turns with the blocks in the
    turned model but not in the table, so the two are different models there (18.5° against
    18.1°); the table keeps the pyramid of the analysis the Masonry tab shows.
    """
    assert critical_tilt(model, azimuth)["critical_tilt_deg"] == pytest.approx(_bisect_turned(model, azimuth),
                                                                               abs=0.05)


@pytest.mark.parametrize("wrong", [None, 3.0, -3.0])
def test_when_the_lp_gives_no_or_a_wrong_angle_bisection_still_finds_it(monkeypatch, wrong):
    """The LP's angle is checked by the verdict; a failed LP (None) or one 3° off leaves a
    bracket that bisection narrows to the same answer."""
    exact = math.degrees(math.atan(1 / 3))
    monkeypatch.setattr(TiltTable, "steepest", lambda self, azimuth_deg=0.0, friction=None, cancel=None:
                        None if wrong is None else exact + wrong)
    r = critical_tilt(_block(1, 1, 3), 0.0)
    assert r["critical_tilt_deg"] == pytest.approx(exact, abs=0.3)
    if wrong is None:     # the mode from the verdict's checks with large friction
        assert r["mode"] == "toppling"
        assert critical_tilt(_block(2, 1, 1, friction=0.3), 0.0)["mode"] == "sliding"
        assert critical_tilt(_block(0.72, 1, 1.0), 0.0)["mode"] == "mixed"


def test_a_set_cancel_stops_the_tilt():
    import threading
    cancel = threading.Event()
    cancel.set()
    with pytest.raises(TiltCancelled):
        critical_tilt(_block(1, 1, 3), 0.0, cancel=cancel)


def test_progress_rises_to_one_at_the_last_step():
    """The Tilt panel's bar: every solve is heard of, the fraction rises and is 1 only at the end."""
    heard = []
    critical_tilt(_block(1, 1, 3), 0.0, progress=lambda f, m: heard.append((f, m)))
    fractions = [f for f, _ in heard]
    assert len(heard) >= 6 and fractions == sorted(fractions)
    assert fractions[-1] == 1.0 and max(fractions[:-1]) < 1.0
    assert any("tilt 18." in m for _, m in heard)      # the angles checked beside the LP's 18.43°

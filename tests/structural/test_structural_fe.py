"""The FE check beside the tributary loads (``lib.solvers.structural.fe``, PyNite plates and members).

Known answers: equilibrium (the FE model's total reaction is the level's load, on every level
of every example), supports that cannot pull (a strip over 8 m and 2 m spans on three walls:
the end wall of the short span pulls −2.25 w elastically, three-moment equation; released,
the short span cantilevers and the other walls carry 3.75 w and 6.25 w by statics; PyNite's
own compression-only springs as the independent reference on a plate whose corners rise),
and continuity over interior supports: two equal continuous spans put
1.25 × the tributary load on the middle support and 0.75 × on the end ones (three-moment
equation, wL/2 · 5/4), a flat plate on 2 × 2 bays of point columns about 1.55 × on the
middle column (≈ 1.25², measured; see FACTS.md "Tributary against continuity").
"""
import json
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import Pynite  # noqa: F401  (PyPI pynitefea; a missing package must fail, not skip)

from lib.model import Building, Column
from lib.solvers.structural import check_building
from lib.solvers.structural.fe import FECheckResult, fe_check, plate_reactions

from structural_helpers import ROOT, one_level

ALL_EXAMPLES = sorted((ROOT / "examples" / "buildings").glob("*.json"))


def test_two_equal_continuous_spans():
    """A 0.5 m strip over three line supports 4 m apart, 10 kN/m²: middle 1.25 × 20 kN."""
    walls = [(0, 0, 0, 0.5), (4, 0, 4, 0.5), (8, 0, 8, 0.5)]
    rx = plate_reactions([(0, 0, 4, 0.5), (4, 0, 8, 0.5)], walls, pressure_kN_m2=10.0, mesh_m=0.25)
    middle = sum(v for (x, _), v in rx.items() if x == 4.0)
    end = sum(v for (x, _), v in rx.items() if x == 0.0)
    assert middle / (4 * 0.5 * 10.0) == pytest.approx(1.25, abs=0.01)
    assert end / (2 * 0.5 * 10.0) == pytest.approx(0.75, abs=0.01)
    assert sum(rx.values()) == pytest.approx(8 * 0.5 * 10.0, rel=1e-9)          # kN


def test_flat_plate_on_two_by_two_bays():
    """12 × 12 m plate on nine point columns: the middle one carries ~1.55 × its 36 m²."""
    cols = [(x, y) for x in (0, 6, 12) for y in (0, 6, 12)]
    rx = plate_reactions([(0, 0, 12, 12)], (), cols, pressure_kN_m2=10.0, mesh_m=1.0)
    assert 1.50 <= rx[(6.0, 6.0)] / (36 * 10.0) <= 1.58
    assert sum(rx.values()) == pytest.approx(144 * 10.0, rel=1e-9)


@pytest.mark.parametrize("path", ALL_EXAMPLES, ids=lambda p: p.stem)
def test_fe_total_reaction_is_the_level_load(path):
    """Equilibrium on every level (ceiling plus loads from above), to 1e-6 relative."""
    b = Building.from_json(path.read_text())
    r = fe_check(b)
    check = check_building(b)
    assert r.status == "done" and [lv.index for lv in r.levels] == [lv.index for lv in check.levels]
    for lv, ck in zip(r.levels, check.levels):
        assert lv.load_kN == pytest.approx(ck.analysis.total_applied_kN, rel=1e-12)
        assert lv.fe_reaction_kN == pytest.approx(lv.load_kN, rel=1e-6)
        # every wall and real column of the grid is listed, and the listed loads add up
        assert len(lv.beams) == sum(bm.kind == "wall" for bm in ck.grid.beams)
        assert len(lv.columns) == sum(not c.is_wall for c in ck.grid.columns)
        assert sum(e.fe_kN for e in (*lv.columns, *lv.beams)) == pytest.approx(lv.fe_reaction_kN, rel=1e-6)
        assert sum(e.tributary_kN for e in (*lv.columns, *lv.beams)) == pytest.approx(lv.load_kN, rel=1e-6)


def test_a_column_in_a_walled_floor_carries_more_than_its_tributary_load():
    """12 × 12 m on its outer walls with a stored column in the middle (beams to the walls in
    four directions): the continuous slab and beams put more on the column than §4.4's split,
    within the continuity figures (at most about 1.25² ≈ 1.56)."""
    b = one_level((0, 0, 12, 12), columns=(Column("C1", 6.0, 6.0),))
    lv = fe_check(b).levels[0]
    (col,) = lv.columns
    assert col.tributary_kN == pytest.approx(4 * 2 * 9 * 25.0 / 2)           # 4 half-beams, kN
    assert 1.0 < col.ratio < 1.6
    assert lv.fe_reaction_kN == pytest.approx(144 * 25.0, rel=1e-6)


def test_result_shape_and_ratio_by_id():
    b = one_level((0, 0, 12, 12), columns=(Column("C1", 6.0, 6.0),))
    r = fe_check(b)
    assert isinstance(r, FECheckResult)
    d = r.to_dict()
    assert set(d) == {"levels", "seconds", "lifted_off"}
    (lv,) = d["levels"]
    assert set(lv) == {"index", "load_kN", "fe_reaction_kN", "columns", "beams", "lifted_off", "partly_lifted"}
    assert set(lv["columns"][0]) == set(lv["beams"][0]) == {"id", "tributary_kN", "fe_kN", "ratio",
                                                            "lifted_fraction"}
    json.dumps(d, allow_nan=False)
    col = r.levels[0].columns[0]
    assert r.ratio_by_id[(0, col.id)] == pytest.approx(col.fe_kN / col.tributary_kN)
    assert r.level(0).ratio_by_id[col.id] == r.ratio_by_id[(0, col.id)]
    with pytest.raises(KeyError, match="level index"):
        r.ratio_by_id.get(col.id)                                        # ids repeat per level
    with pytest.raises(AttributeError):
        r.seconds = 0.0                                                  # frozen


def test_cancel_stops_before_the_next_level():
    b = Building.from_json((ROOT / "examples" / "buildings" / "14_building_D.json").read_text())
    ev = threading.Event()
    ev.set()
    r = fe_check(b, cancel=ev)
    assert r.status == "cancelled" and r.levels == ()
    seen = []
    fe_check(one_level((0, 0, 6, 4)), progress=lambda f, m: seen.append(f))
    assert seen[0] == 0.0 and seen[-1] == 1.0


def test_fe_check_cli():
    path = ROOT / "examples" / "buildings" / "11_building_A.json"
    p = subprocess.run([sys.executable, "-m", "lib.solvers.structural", "fe-check", str(path)], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert set(out) == {"levels", "seconds", "lifted_off"}
    assert out["levels"][0]["fe_reaction_kN"] == pytest.approx(out["levels"][0]["load_kN"], rel=1e-6)
    bad = subprocess.run([sys.executable, "-m", "lib.solvers.structural", "fe-check", str(path), "--mesh", "0"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "mesh" in bad.stderr and "Traceback" not in bad.stderr


# ---------------------------------------------------------------------------------------
# supports that cannot pull
# ---------------------------------------------------------------------------------------
STRIP = [(0, 0, 8, 0.5), (8, 0, 10, 0.5)]                     # spans of 8 m and 2 m, 0.5 m wide
STRIP_WALLS = [(0, 0, 0, 0.5), (8, 0, 8, 0.5), (10, 0, 10, 0.5)]


def _by_x(rx):
    out = {}
    for (x, _), v in rx.items():
        out[x] = out.get(x, 0.0) + v
    return out


def test_strip_elastic_end_reaction_pulls():
    """Supports that hold both ways: the three-moment equation gives M_B = −w(8³ + 2³)/(8·10)
    = −6.5 w, so the end wall of the 2 m span pulls w·2/2 − 6.5 w/2 = −2.25 w."""
    w = 10.0 * 0.5                                                   # kN/m of strip
    rx = _by_x(plate_reactions(STRIP, STRIP_WALLS, pressure_kN_m2=10.0, mesh_m=0.25, compression_only=False))
    assert rx[10.0] / w == pytest.approx(-2.25, rel=0.01)
    assert rx[0.0] / w == pytest.approx(3.1875, rel=0.01)           # 4 w + M_B / 8
    assert sum(rx.values()) == pytest.approx(10 * w, rel=1e-9)


def test_strip_end_wall_lifts_off_and_the_short_span_cantilevers():
    """Compression-only: the end wall lifts off, the 2 m span is a cantilever over the middle
    wall, and statics gives 3.75 w and 6.25 w."""
    w = 10.0 * 0.5
    res = plate_reactions(STRIP, STRIP_WALLS, pressure_kN_m2=10.0, mesh_m=0.25)
    rx = _by_x(res)
    assert rx[10.0] == 0.0
    assert rx[0.0] / w == pytest.approx(3.75, rel=1e-6)
    assert rx[8.0] / w == pytest.approx(6.25, rel=1e-6)
    assert {x for x, _ in res.lifted} == {10.0}
    assert min(res.values()) >= 0.0


def _pynite_compression_only(slabs, walls, pressure, mesh_m):
    """The same plate in PyNite itself, supports as stiff one-way springs solved by its own
    tension/compression-only iteration (``FEModel3D.analyze``): {(x, y): upward kN}."""
    from Pynite import FEModel3D
    from lib.solvers.structural.fe import mesh_coordinates
    xs = mesh_coordinates([v for r in slabs for v in (r[0], r[2])], mesh_m)
    ys = mesh_coordinates([v for r in slabs for v in (r[1], r[3])], mesh_m)
    m = FEModel3D()
    m.add_material("c", 30e6, 12.5e6, 0.2, 25.0)
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            m.add_node(f"N{i}_{j}", x, y, 0.0)
    for i in range(len(xs) - 1):
        for j in range(len(ys) - 1):
            q = m.add_quad(f"Q{i}_{j}", f"N{i}_{j}", f"N{i + 1}_{j}", f"N{i + 1}_{j + 1}", f"N{i}_{j + 1}", 0.25, "c")
            m.add_quad_surface_pressure(q, pressure)
    on = {}
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            name = f"N{i}_{j}"
            m.def_support(name, True, True, False, False, False, True)
            if any(min(a, c) - 1e-9 <= x <= max(a, c) + 1e-9 and min(b, d) - 1e-9 <= y <= max(b, d) + 1e-9
                   for a, b, c, d in walls):
                m.def_support_spring(name, "DZ", 1e10, "+")            # resists the load's sense only
                on[(x, y)] = name
    m.analyze(check_stability=False)
    return {k: -m.nodes[n].RxnFZ["Combo 1"] for k, n in on.items()}


def test_plate_corners_rise_as_with_pynite_compression_only_springs():
    """A 6 × 4 m plate on its four edges: elastically its corners pull (the corner forces of a
    plate on line supports); compression-only, node by node the same reactions as PyNite's
    one-way springs, none below zero."""
    slabs = [(0, 0, 6, 4)]
    walls = [(0, 0, 6, 0), (6, 0, 6, 4), (0, 4, 6, 4), (0, 0, 0, 4)]
    elastic = plate_reactions(slabs, walls, pressure_kN_m2=10.0, mesh_m=0.5, compression_only=False)
    assert elastic[(0.0, 0.0)] < 0.0 and not elastic.lifted
    ours = plate_reactions(slabs, walls, pressure_kN_m2=10.0, mesh_m=0.5)
    ref = _pynite_compression_only(slabs, walls, 10.0, 0.5)
    assert set(ours) == set(ref)
    for k in ref:
        assert ours[k] == pytest.approx(ref[k], abs=1e-3 * 240 / len(ref)), k
    assert {k for k, v in ref.items() if abs(v) < 1e-6} == set(ours.lifted)
    assert (0.0, 0.0) in ours.lifted and min(ours.values()) >= 0.0
    assert sum(ours.values()) == pytest.approx(6 * 4 * 10.0, rel=1e-9)


@pytest.mark.parametrize("path", ALL_EXAMPLES, ids=lambda p: p.stem)
def test_no_fe_load_is_negative(path):
    """Every reported FE load is ≥ 0 and each level's FE reactions add up to its load."""
    r = fe_check(Building.from_json(path.read_text()))
    assert r.status == "done"
    for lv in r.levels:
        loads = [e.fe_kN for e in (*lv.columns, *lv.beams)]
        assert min(loads) >= 0.0, lv.index
        assert sum(loads) == pytest.approx(lv.load_kN, rel=0.01)
        for e in (*lv.columns, *lv.beams):
            assert 0.0 <= e.lifted_fraction <= 1.0
            if e.lifted_off:
                assert e.fe_kN == 0.0
        assert set(lv.lifted_off).isdisjoint(lv.partly_lifted)


def test_the_supports_that_pulled_lift_off(examples):
    """Elastically, building D's column c20 on level 2 pulled −573 kN and building C's wall
    b29 on level 0 −254 kN; they lift off whole and are reported so."""
    d = fe_check(examples["14_building_D"])
    lv2 = d.level(2)
    c20 = next(e for e in lv2.columns if e.id == "c20")
    assert c20.fe_kN == 0.0 and c20.lifted_off and c20.tributary_kN > 100.0
    assert "c20" in lv2.lifted_off and (2, "c20") in d.lifted_off
    assert {"level": 2, "id": "c20"} in d.to_dict()["lifted_off"]
    assert '"fe_kN": -' not in json.dumps(d.to_dict())                 # no load below zero, not even -0.0
    c = fe_check(examples["13_building_C"]).level(0)
    b29 = next(e for e in c.beams if e.id == "b29")
    assert b29.fe_kN == 0.0 and "b29" in c.lifted_off
    assert c.to_dict()["beams"][[e.id for e in c.beams].index("b29")]["lifted_fraction"] == 1.0


def test_a_plate_that_only_stands_by_pulling_is_named_not_solved():
    """A strip over 2 m with an 8 m overhang: by statics the back wall must hold it down
    (−75 kN against 125 kN on the front wall, 50 kN of load); a wall that cannot pull lets
    it tip, and the model says so instead of returning numbers."""
    import numpy as np
    slabs, walls = [(0, 0, 2, 0.5), (2, 0, 10, 0.5)], [(0, 0, 0, 0.5), (2, 0, 2, 0.5)]
    elastic = _by_x(plate_reactions(slabs, walls, pressure_kN_m2=10.0, mesh_m=0.5, compression_only=False))
    assert elastic[0.0] == pytest.approx(-75.0, rel=1e-6) and elastic[2.0] == pytest.approx(125.0, rel=1e-6)
    with pytest.raises(np.linalg.LinAlgError, match="tip off its supports"):
        plate_reactions(slabs, walls, pressure_kN_m2=10.0, mesh_m=0.5)

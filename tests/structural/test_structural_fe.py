"""The FE check beside the tributary loads (``lib.solvers.structural.fe``, PyNite plates and members).

Known answers: equilibrium (the FE model's total reaction is the level's load, on every level
of every example), and continuity over interior supports: two equal continuous spans put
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
    assert set(d) == {"levels", "seconds"}
    (lv,) = d["levels"]
    assert set(lv) == {"index", "load_kN", "fe_reaction_kN", "columns", "beams"}
    assert set(lv["columns"][0]) == set(lv["beams"][0]) == {"id", "tributary_kN", "fe_kN", "ratio"}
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
    assert set(out) == {"levels", "seconds"}
    assert out["levels"][0]["fe_reaction_kN"] == pytest.approx(out["levels"][0]["load_kN"], rel=1e-6)
    bad = subprocess.run([sys.executable, "-m", "lib.solvers.structural", "fe-check", str(path), "--mesh", "0"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "mesh" in bad.stderr and "Traceback" not in bad.stderr

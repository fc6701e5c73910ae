"""Why an element carries its load: ``explain`` and ``python -m lib.solvers.structural explain``.

Hand-computed tributary areas on the 8 × 5 m box (45° rule, §4.4): the one slab has a = 5 m,
so each long side carries two triangles of 2.5²/2 = 3.125 m² and a 3 × 2.5 = 7.5 m² rectangle,
13.75 m²; each short side two triangles, 6.25 m² (13.75·2 + 6.25·2 = 40 m², the slab).
"""
import json
import subprocess
import sys

import pytest

from lib.model import Beam, Building, Level, Materials
from lib.solvers.structural import check_building, optimize_building
from lib.solvers.structural.explain import ExplainError, explain, wall_column_terms
from lib.solvers.structural.loads import beta_concentrated

from structural_helpers import EXAMPLES, ROOT

C_CEIL = Materials().C_ceil_kN_m2      # 25 kN/m²


def box(storeys=1, **level):
    return Building(levels=tuple(Level(f"L{k}", 3.0, (0.0, 0.0, 8.0, 5.0), **level) for k in range(storeys)))


def beam_at(result, k, x0, y0, x1, y1):
    """The grid id of the beam of level k from (x0, y0) to (x1, y1)."""
    g = result.levels[k].grid
    return next(b.id for b in g.beams if (b.x0, b.y0, b.x1, b.y1) == (x0, y0, x1, y1))


def column_at(result, k, x, y):
    g = result.levels[k].grid
    return next(c.id for c in g.columns if (c.x, c.y) == (x, y))


def total(out):
    return sum(p["kN"] for p in out["parts"])


@pytest.mark.parametrize("side, rect, area", [("south", (0, 0, 8, 0), 13.75), ("north", (0, 5, 8, 5), 13.75),
                                              ("west", (0, 0, 0, 5), 6.25), ("east", (8, 0, 8, 5), 6.25)])
def test_one_storey_walls_carry_their_tributary_areas(side, rect, area):
    b = box()
    r = check_building(b)
    ident = beam_at(r, 0, *rect)
    out = explain(b, "L0", ident)
    assert out["kind"] == "wall_beam"
    assert [(p["kind"], p["from"]) for p in out["parts"]] == [("slab", "s0")]
    assert out["parts"][0]["area_m2"] == pytest.approx(area)
    assert out["load_kN"] == pytest.approx(area * C_CEIL) == pytest.approx(total(out))
    assert out["load_kN"] == r.levels[0].analysis.beam_load_kN[int(ident[1:])]
    assert out["path"] == [f"L0:{ident}", "ground"]
    # eq. (6): l · T_wall · C_wall
    length = abs(rect[2] - rect[0]) + abs(rect[3] - rect[1])
    assert out["capacity_kN"] == pytest.approx(length * 0.25 * Materials().C_wall_kN_m2)
    assert out["capacity"]["equation"] == "6"
    # the drawn load area is the area counted: shoelace over its polygons
    polys = out["parts"][0]["shapes"]
    drawn = sum(abs(sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(p, p[1:] + p[:1]))) / 2 for p in polys)
    assert drawn == pytest.approx(area)


def test_two_storeys_the_ground_floor_wall_carries_its_slab_and_the_wall_above():
    b = box(2)
    r = check_building(b)
    south0, south1 = beam_at(r, 0, 0, 0, 8, 0), beam_at(r, 1, 0, 0, 8, 0)
    out = explain(b, "L0", south0)
    parts = {(p["kind"], p["from"]): p for p in out["parts"]}
    assert set(parts) == {("slab", "s0"), ("above", f"L1:{south1}")}
    assert parts[("slab", "s0")]["area_m2"] == pytest.approx(13.75)
    assert parts[("above", f"L1:{south1}")]["area_m2"] == pytest.approx(13.75)   # L1's ceiling on its wall
    assert out["load_kN"] == pytest.approx(2 * 13.75 * C_CEIL) == pytest.approx(total(out))
    top = explain(b, "L1", south1)
    assert top["load_kN"] == pytest.approx(13.75 * C_CEIL)
    assert top["path"] == [f"L1:{south1}", f"L0:{south0}", "ground"]
    west0 = beam_at(r, 0, 0, 0, 0, 5)
    assert explain(b, 0, west0)["load_kN"] == pytest.approx(2 * 6.25 * C_CEIL)


def test_a_real_beam_passes_its_slab_areas_to_its_wall_columns_half_each():
    """A stored beam across the box at x = 4: two 4 × 5 slabs, a = 4, so each side of the beam
    (l = 5) carries triangles of 2 m² each and a 1 × 2 m² rectangle, 6 m²: 12 m² on the beam,
    6 m² (150 kN) to each of its end columns by symmetry (eq. 5)."""
    b = box(beams=(Beam("B1", 4.0, 0.0, 4.0, 5.0),))
    r = check_building(b)
    beam = beam_at(r, 0, 4.0, 0.0, 4.0, 5.0)
    out = explain(b, "L0", beam)
    assert out["kind"] == "real_beam" and out["capacity_kN"] is None
    assert sorted(p["area_m2"] for p in out["parts"]) == [pytest.approx(6.0), pytest.approx(6.0)]
    assert out["load_kN"] == pytest.approx(12 * C_CEIL)
    south, north = column_at(r, 0, 4.0, 0.0), column_at(r, 0, 4.0, 5.0)
    assert out["path"][:3] == [f"L0:{beam}", f"L0:{south}", f"L0:{north}"] and out["path"][-1] == "ground"
    col = explain(b, "L0", south)
    assert col["kind"] == "wall_column"
    assert [(p["kind"], p["from"]) for p in col["parts"]] == [("beam", beam)]
    assert col["load_kN"] == pytest.approx(6 * C_CEIL) == pytest.approx(total(col))
    assert col["capacity"]["equation"] == "7–8" and "β" in col["capacity"]["symbols"]


def test_a_column_carries_the_column_above():
    """A stored column in the middle of both storeys of a 10 × 8 box with beams to the walls:
    the ground floor's column carries the reactions of its own beams and the column above."""
    lv = dict(columns=(), beams=(Beam("B1", 5.0, 0.0, 5.0, 8.0), Beam("B2", 0.0, 4.0, 10.0, 4.0)))
    b = Building(levels=tuple(Level(f"L{k}", 3.0, (0.0, 0.0, 10.0, 8.0), **lv) for k in range(2)))
    r = check_building(b)
    c0, c1 = column_at(r, 0, 5.0, 4.0), column_at(r, 1, 5.0, 4.0)
    up = explain(b, "L1", c1)
    down = explain(b, "L0", c0)
    assert down["kind"] == "real_column"
    above = [p for p in down["parts"] if p["kind"] == "above"]
    assert [p["from"] for p in above] == [f"L1:{c1}"] and above[0]["kN"] == pytest.approx(up["load_kN"])
    assert down["load_kN"] == pytest.approx(total(down)) and down["load_kN"] == pytest.approx(2 * up["load_kN"])
    assert up["path"][:2] == [f"L1:{c1}", f"L0:{c0}"] and up["path"][-1] == "ground"


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_parts_add_up_to_every_load_of_the_examples(path):
    b = Building.from_json(path.read_text())
    r = check_building(b)
    for lv in r.levels:
        lid = r.building.levels[lv.index].id
        a = lv.analysis
        for k, c in enumerate(lv.grid.columns):
            out = explain(b, lid, c.id, r)
            assert total(out) == pytest.approx(a.column_load_kN[k], abs=1e-6)
            assert out["path"][-1] == "ground"
            if c.is_wall:     # the terms shown give the β the analysis used (eq. 8)
                t = wall_column_terms(lv.grid, k, b.materials.wall_thickness_m)
                assert beta_concentrated(t["a_l_m"], t["h_c_m"], t["A_b_m2"], t["A_cf_m2"]) == \
                    pytest.approx(a.column_beta[k])
        for k, bm in enumerate(lv.grid.beams):
            out = explain(b, lid, bm.id, r)
            assert total(out) == pytest.approx(a.beam_load_kN[k], abs=1e-6)
        named = [p for bm in lv.grid.beams for p in explain(b, lid, bm.id, r)["parts"] if p["kind"] == "above"]
        assert all(not p["from"].endswith("(walls above)") for p in named)   # every load from above is named


def test_parts_add_up_on_an_optimized_building():
    a = next(p for p in EXAMPLES if p.stem == "11_building_A")
    res = optimize_building(Building.from_json(a.read_text()), time_limit_s=20)
    b = res.optimized if res.optimized is not None else res.building
    r = check_building(b)
    for lv in r.levels:
        for k, c in enumerate(lv.grid.columns):
            out = explain(b, lv.index, c.id, r)
            assert total(out) == pytest.approx(lv.analysis.column_load_kN[k], abs=1e-6)


def test_bad_level_or_element_is_one_plain_sentence():
    b = box()
    with pytest.raises(ExplainError, match="no level 'L7'"):
        explain(b, "L7", "b0")
    with pytest.raises(ExplainError, match="no column, beam or slab 'w12'"):
        explain(b, "L0", "w12")


def run(*args):
    return subprocess.run([sys.executable, "-m", "lib.solvers.structural", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_command_line(tmp_path):
    path = tmp_path / "box.json"
    path.write_text(box(2).to_json())
    r = check_building(box(2))
    south0 = beam_at(r, 0, 0, 0, 8, 0)
    p = run("explain", path, "--level", "L0", "--element", south0)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert set(out) >= {"level", "element", "kind", "load_kN", "capacity_kN", "parts", "path"}
    assert out["level"] == "L0" and out["element"] == south0 and out["kind"] == "wall_beam"
    assert all(set(q) == {"from", "kind", "kN", "area_m2"} for q in out["parts"])
    assert sum(q["kN"] for q in out["parts"]) == pytest.approx(out["load_kN"]) == pytest.approx(687.5)
    assert out["path"][-1] == "ground"
    for args, needle in ((("--level", "L9", "--element", "b0"), "no level 'L9'"),
                         (("--level", "L0", "--element", "x1"), "no column, beam or slab 'x1'")):
        p = run("explain", path, *args)
        assert p.returncode == 2 and p.stdout == ""
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0] and "Traceback" not in p.stderr
    p = run("explain", tmp_path / "missing.json", "--level", "L0", "--element", "b0")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1


def test_docstring_examples():
    import doctest
    import lib.solvers.structural.explain as module
    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0

"""A plan's walls as masonry blocks (issue 17 §1): volumes, counts, no overlaps, it stands."""
import itertools
import json
import pathlib
import subprocess
import sys

import pytest

from lib.model import Building
from lib.solvers.masonry import analyze
from lib.solvers.masonry.from_building import from_building

ROOT = pathlib.Path(__file__).resolve().parents[2]
T, H = 0.25, 3.0


def _box_building(openings=(), rooms=None, levels=1):
    rooms = rooms or [{"id": "r1", "name": "room", "rect": [0, 0, 8, 5]}]
    lv = [{"id": f"L{k}", "height_m": H, "boundary": [0, 0, 8, 5], "rooms": rooms,
           "openings": list(openings) if k == 0 else []} for k in range(levels)]
    return Building.from_dict({"schema": 1, "type": "building", "name": "box",
                               "materials": {"wall_thickness_m": T}, "levels": lv})


DOOR = {"id": "d1", "kind": "door", "host": "boundary", "side": "south", "offset_m": 2.0, "width_m": 1.0,
        "height_m": 2.1}
WINDOW = {"id": "w1", "kind": "window", "host": "boundary", "side": "north", "offset_m": 3.0, "width_m": 1.5,
          "height_m": 1.2, "sill_m": 0.9}


def _free(a):
    return [b for b in a.blocks if not b.support]


def _kinds(a):
    out = {}
    for b in _free(a):
        kind = "".join(c for c in b.id.rsplit("_", 1)[-1] if c.isalpha())
        out[kind] = out.get(kind, 0) + 1
    return out


def _no_overlaps(a):
    boxes = []
    for b in _free(a):
        xs, ys, zs = zip(*b.vertices)
        boxes.append((min(xs), max(xs), min(ys), max(ys), min(zs), max(zs)))
    for p, q in itertools.combinations(boxes, 2):
        ov = 1.0
        for k in range(3):
            ov *= max(0.0, min(p[2 * k + 1], q[2 * k + 1]) - max(p[2 * k], q[2 * k]))
        assert ov < 1e-9, (p, q)


def test_box_with_a_door_and_a_window_has_the_walls_volume_less_the_openings():
    a = from_building(_box_building([DOOR, WINDOW]))
    r = analyze(a)
    vol = sum(b.volume_m3 for b in r.blocks if not b.support)
    expected = 2 * (8 + 5) * T * H - (1.0 * 2.1 + 1.5 * 1.2) * T
    assert vol == pytest.approx(expected, abs=1e-9)
    _no_overlaps(a)
    k = _kinds(a)
    assert k["lintel"] == 2 and k["sill"] == 1 and k["jamb"] == 4
    # four walls, the south and north split by their opening: piers either side of each
    assert k["pier"] == 2 + 2 + 2
    assert r.feasible


def test_inner_walls_are_split_at_junctions_and_filled_once():
    rooms = [{"id": "a", "rect": [0, 0, 3, 5]}, {"id": "b", "rect": [3, 0, 8, 2]}, {"id": "c", "rect": [3, 2, 8, 5]}]
    a = from_building(_box_building(rooms=rooms))
    _no_overlaps(a)
    vol = sum(b.volume_m3 for b in analyze(a).blocks if not b.support)
    # centre lines: perimeter 26 m, x = 3 (5 m) and y = 2 from 3 to 8 (5 m); each of the four
    # T-junctions ((3, 0), (3, 5), (3, 2), (8, 2)) has the stem's centre line reach T/2 into the
    # wall it meets, counted twice by centre-line length × T
    assert vol == pytest.approx((26 + 5 + 5 - 4 * T / 2) * T * H, abs=1e-9)
    assert _kinds(a)["pier"] == 4 + 2 + 1 + 1 + 2      # south, north split by x=3; x=3 split by y=2; east by y=2


def test_storeys_stack_on_slabs_and_the_house_stands():
    b = Building.from_json((ROOT / "examples" / "buildings" / "02_house_two_storey.json").read_text())
    one = from_building(b, level="L0")
    both = from_building(b, all_levels=True, slabs_m=0.2)
    _no_overlaps(both)
    slabs = [x for x in both.blocks if x.id.endswith("_slab")]
    assert len(slabs) == 2
    top = max(v[2] for x in both.blocks for v in x.vertices)
    assert top == pytest.approx(2.9 + 0.2 + 2.8 + 0.2)
    assert analyze(one).feasible and analyze(both).feasible
    with pytest.raises(ValueError, match="no level 'L9'"):
        from_building(b, level="L9")


def test_command_line_prints_an_assembly_and_refuses_bad_input(tmp_path):
    path = tmp_path / "box.json"
    path.write_text(_box_building([DOOR]).to_json())
    out = subprocess.run([sys.executable, "-m", "lib.solvers.masonry", "from-building", str(path)],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    d = json.loads(out.stdout)
    assert d["type"] == "assembly" and any(b["support"] for b in d["blocks"])
    bad = subprocess.run([sys.executable, "-m", "lib.solvers.masonry", "from-building", str(path), "--slabs", "-1"],
                         capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2 and "slabs" in bad.stderr and bad.stderr.count("\n") == 1

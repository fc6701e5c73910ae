"""Shared plans for the Structure tests (all dimensions in metres, loads in kN)."""
from pathlib import Path

from lib.model import Building, Level, Materials, Room

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples" / "buildings").glob("1[1-4]_building_*.json"))


def one_level(boundary, **kw) -> Building:
    height = kw.pop("height_m", 3.0)
    materials = kw.pop("materials", Materials())
    return Building(levels=(Level(id="L0", height_m=height, boundary=tuple(boundary), **kw),), materials=materials)


def rooms_building(n=3, size_m=5.0, storeys=3, **materials) -> Building:
    """``storeys`` storeys of n × n square rooms ``size_m`` wide (the weak-walls case of the
    stabilization tests and benchmarks/structure.py)."""
    levels = []
    for s in range(storeys):
        rooms = tuple(Room(f"R{s}_{i}{j}", (i * size_m, j * size_m, (i + 1) * size_m, (j + 1) * size_m))
                      for i in range(n) for j in range(n))
        levels.append(Level(f"L{s}", 3.0, (0.0, 0.0, n * size_m, n * size_m), rooms=rooms))
    return Building(tuple(levels), Materials(**materials))


def assert_nothing_added(res, building):
    """An unstable result keeps the plan as it was: nothing added on any level, and every
    level's grid is the initial one."""
    from lib.solvers.structural.analysis import analyze_building
    assert res.status == "unstable" and not res.feasible
    assert res.totals == {"real_columns": 0, "wall_columns": 0, "real_beams": 0}
    assert res.optimized == res.building
    initial = analyze_building(res.building)
    for lv, ini in zip(res.levels, initial):
        assert lv.added == {"real_columns": 0, "wall_columns": 0, "real_beams": 0}
        assert [(c.x, c.y, c.kind) for c in lv.grid.columns] == [(c.x, c.y, c.kind) for c in ini.grid.columns]
        assert lv.members["real_columns"] == sum(not c.is_wall for c in ini.grid.columns)


def consistency_check_passes(b) -> bool:
    from lib.solvers.structural import consistency_check
    r = consistency_check(b)
    return r.violations == () and r.adjusted == ()

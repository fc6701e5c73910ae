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

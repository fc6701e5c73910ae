"""Shared plans for the Structure tests (all dimensions in metres, loads in kN)."""
from pathlib import Path

from lib.model import Building, Level, Materials

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples" / "buildings").glob("1[1-4]_building_*.json"))


def one_level(boundary, **kw) -> Building:
    height = kw.pop("height_m", 3.0)
    materials = kw.pop("materials", Materials())
    return Building(levels=(Level(id="L0", height_m=height, boundary=tuple(boundary), **kw),), materials=materials)

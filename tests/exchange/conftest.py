"""Fixtures of the exchange tests: example documents, a cast precast layout, an optimized house."""
import io
import pathlib

import pytest

from lib.model import Building, Program

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILDINGS = sorted((ROOT / "examples" / "buildings").glob("*.json"))


def load_building(path) -> Building:
    return Building.from_json(pathlib.Path(path).read_text())


def box_building(w=8.0, d=5.0, t=0.25, h=3.0) -> Building:
    return Building.from_dict({"schema": 1, "type": "building", "name": "Box",
                               "materials": {"wall_thickness_m": t},
                               "levels": [{"id": "L0", "height_m": h, "boundary": [0, 0, w, d]}]})


def read_dxf(data: bytes):
    import ezdxf
    return ezdxf.read(io.StringIO(data.decode("utf-8")))


def read_ifc(data: bytes):
    import ifcopenshell
    return ifcopenshell.file.from_string(data.decode("utf-8"))


def _rooms(xs, ys, prefix):
    out = []
    for i in range(len(xs) - 1):
        for j in range(len(ys) - 1):
            n = len(out) + 1
            out.append({"id": f"{prefix}{n}", "name": f"Room {prefix}{n}", "rect": [xs[i], ys[j], xs[i + 1], ys[j + 1]]})
    return out


@pytest.fixture(scope="session")
def optimized_house():
    """A 14 m square two-storey house whose floors share no interior wall: the upper
    ceiling spans 14 m (> 8 m), so the optimization adds a real column and beams, which
    the user accepts (the optimized building, with its members stored on the level)."""
    from lib.solvers.structural import optimize_building
    b = Building.from_dict({"schema": 1, "type": "building", "name": "House with added columns", "levels": [
        {"id": "G", "height_m": 3.0, "boundary": [0, 0, 14, 14], "rooms": _rooms([0, 7, 14], [0, 7, 14], "G"),
         "openings": [{"id": "D1", "kind": "door", "host": "boundary", "side": "south", "offset_m": 2.0,
                       "width_m": 1.0, "height_m": 2.1}]},
        {"id": "U", "height_m": 3.0, "boundary": [0, 0, 14, 14], "rooms": _rooms([0, 4.5, 9.5, 14], [0, 4.5, 9.5, 14], "U"),
         "openings": [{"id": "W1", "kind": "window", "host": "boundary", "side": "north", "offset_m": 5.0,
                       "width_m": 1.5, "height_m": 1.2}]}]})
    res = optimize_building(b, time_limit_s=60)
    assert res.status == "stable"
    out = res.optimized
    assert sum(len(lv.columns) for lv in out.levels) >= 1
    return out


@pytest.fixture(scope="session")
def cast_flat():
    """The two-bedroom flat laid out and cast by the Precast pipeline (Liu et al. 2013)."""
    from lib.solvers.precast.pipeline import generate_layout
    program = Program.from_json((ROOT / "examples" / "programs" / "02_two_bedroom_flat.json").read_text())
    res = generate_layout(program, time_limit_s=5.0)
    assert res.casting is not None
    return res

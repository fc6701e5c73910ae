"""Wall pieces and stair profiles: the defining properties on random plans."""
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Polygon, box
from shapely.ops import unary_union

from lib.exchange.geometry import net_room_polygon, stair_flights, wall_pieces
from lib.model import Level, Room, Stair


def guillotine(rect, cuts):
    """Rooms of a rectangle split by a list of (fraction, horizontal?) cuts, biggest room first."""
    rooms = [rect]
    for frac, horizontal in cuts:
        rooms.sort(key=lambda r: -(r[2] - r[0]) * (r[3] - r[1]))
        x0, y0, x1, y1 = rooms.pop(0)
        if horizontal and y1 - y0 > 2.0:
            y = round(y0 + 1.0 + frac * (y1 - y0 - 2.0), 2)
            rooms += [(x0, y0, x1, y), (x0, y, x1, y1)]
        elif x1 - x0 > 2.0:
            x = round(x0 + 1.0 + frac * (x1 - x0 - 2.0), 2)
            rooms += [(x0, y0, x, y1), (x, y0, x1, y1)]
        else:
            rooms.append((x0, y0, x1, y1))
    return rooms


@settings(max_examples=40, deadline=None)
@given(w=st.floats(4.0, 20.0), d=st.floats(4.0, 15.0), t=st.sampled_from([0.2, 0.25, 0.3]),
       cuts=st.lists(st.tuples(st.floats(0.0, 1.0), st.booleans()), max_size=6))
def test_pieces_tile_the_wall_region_without_overlap(w, d, t, cuts):
    """The pieces cover exactly the exterior ring (t inside the envelope) and the interior
    strips (t/2 each side of every room side inside), each piece once, and each is a strip
    of the wall thickness."""
    w, d = round(w, 2), round(d, 2)
    rooms = guillotine((0.0, 0.0, w, d), cuts)
    lv = Level("L0", 3.0, (0.0, 0.0, w, d), rooms=tuple(Room(f"R{k}", r, f"R{k}") for k, r in enumerate(rooms)))
    pieces = wall_pieces(lv, t)
    env = box(0, 0, w, d)
    ring = env.difference(env.buffer(-t, join_style=2))
    sides = [LineString(s) for x0, y0, x1, y1 in rooms
             for s in (((x0, y0), (x1, y0)), ((x0, y1), (x1, y1)), ((x0, y0), (x0, y1)), ((x1, y0), (x1, y1)))]
    inner = unary_union([s.buffer(t / 2, cap_style=2, join_style=2) for s in sides]).intersection(env)
    region = ring.union(inner)
    union = unary_union([p.polygon for p in pieces])
    assert union.symmetric_difference(region).area < 1e-6
    assert sum(p.polygon.area for p in pieces) == pytest.approx(union.area, abs=1e-6)
    for p in pieces:
        x0, y0, x1, y1 = p.polygon.bounds
        assert (y1 - y0 if p.axis == "x" else x1 - x0) == pytest.approx(t, abs=1e-9)
    for r in rooms:   # a room's floor inside its walls: t in from the envelope, t/2 from a neighbour
        net = net_room_polygon(r, pieces)
        assert net.area < (r[2] - r[0]) * (r[3] - r[1])
        assert net.intersection(union).area < 1e-9


@pytest.mark.parametrize("direction", ["+x", "-x", "+y", "-y"])
@pytest.mark.parametrize("height", [2.6, 2.9, 3.5])
@pytest.mark.parametrize("ratio", [0.3, 0.5, 0.7])
def test_stair_profile_is_a_simple_polygon_with_equal_risers(direction, height, ratio):
    """Risers at most 0.18 m, all equal; the profile is one simple polygon within the run and
    one riser short of the storey (the top riser is the floor's edge)."""
    rect = (0.0, 0.0, 5.0, 1.2) if direction in ("+x", "-x") else (0.0, 0.0, 1.2, 5.0)
    st_ = Stair("S", rect, direction, ratio)
    risers, pts = stair_flights(st_, height)
    poly = Polygon(pts)
    assert poly.is_valid and poly.area > 0
    rise = height / risers
    assert rise <= 0.18 + 1e-12 and height / (risers - 1) > 0.18
    x0, y0, x1, y1 = poly.bounds
    assert (x0, y0, x1) == pytest.approx((0.0, 0.0, 5.0)) and y1 == pytest.approx(height - rise)
    steps = sorted({round(b, 9) for a, b in pts if b > 0})
    heights = [round(k * rise, 9) for k in range(1, risers)]
    assert set(heights) <= set(steps)

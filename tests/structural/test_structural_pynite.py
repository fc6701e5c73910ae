"""Cross-check of the load model (§4.4) against a plate-and-member finite-element model (PyNite).

The floor's slabs are MITC4 plates (0.25 m concrete, E = 30 GPa) on a mesh conforming to the
grid, loaded by C_ceil; walls are vertical line supports, real columns point supports and real
beams stiff frame members (0.3 x 0.6 m). Each wall beam is compared with what the FE model
puts on its nodes (interior nodes fully, end nodes shared among the walls meeting there);
our side counts its slab loads plus an equal share of the concentrated loads of its end wall
columns, the same bookkeeping. Real columns are compared node to node.

Tolerance, and why. The load model splits each slab by 45° lines as if it were simply
supported on its own four sides. A real plate is continuous over interior supports, which
draw more than their tributary share: a two-span continuous beam puts 1.25 × its tributary
load on the middle support and 0.75 × on the end ones, and a column under two continuous
beams carrying a continuous slab compounds that, up to 1.25² ≈ 1.56. So:

- totals agree to rounding (equilibrium);
- on plain floors every real column gets between 1.0 and 1.6 times our load in the FE model,
  and every wall between 0.6 and 1.0 times (it carries the complement);
- on a look-alike with projections and openings, short wall pieces at re-entrant corners
  see the plate's corner forces (the FE model even pulls on some), so there the test compares
  what all real columns and what all walls carry together, with the same brackets.
"""
import numpy as np
import pytest

import Pynite  # noqa: F401  (PyPI pynitefea; a missing package must fail, not skip)

from lib.solvers.structural import optimize_building  # noqa: E402
from lib.solvers.structural.grid import BEAM_WALL  # noqa: E402

from structural_helpers import one_level  # noqa: E402

MESH_M = 0.5
COLUMN_RATIO = (1.0, 1.6)   # FE / ours, interior supports of a continuous slab
WALL_RATIO = (0.6, 1.0)     # FE / ours, edge supports


def _coords(values, step):
    vs = sorted(set(round(v, 6) for v in values))
    out = []
    for a, b in zip(vs, vs[1:]):
        n = max(1, int(np.ceil((b - a) / step - 1e-9)))
        out.extend(a + (b - a) * k / n for k in range(n))
    out.append(vs[-1])
    return [round(v, 6) for v in out]


def fe_reactions(grid, C_ceil):
    """Vertical reactions (kN) of the FE model at every support node, by (x, y)."""
    from Pynite import FEModel3D
    m = FEModel3D()
    m.add_material("concrete", 30e6, 12.5e6, 0.2, 25.0)
    m.add_section("beam", 0.18, 0.0054, 0.00135, 0.003)
    slabs = [s for s in grid.slabs if not s.is_void]
    xs = _coords([v for s in slabs for v in (s.rect[0], s.rect[2])], MESH_M)
    ys = _coords([v for s in slabs for v in (s.rect[1], s.rect[3])], MESH_M)
    names = {}

    def node(x, y):
        key = (x, y)
        if key not in names:
            names[key] = m.add_node(f"N{len(names)}", x, y, 0.0)
        return names[key]
    q = 0
    for s in slabs:
        x0, y0, x1, y1 = s.rect
        cx = [x for x in xs if x0 - 1e-9 <= x <= x1 + 1e-9]
        cy = [y for y in ys if y0 - 1e-9 <= y <= y1 + 1e-9]
        for xa, xb in zip(cx, cx[1:]):
            for ya, yb in zip(cy, cy[1:]):
                name = m.add_quad(f"Q{q}", node(xa, ya), node(xb, ya), node(xb, yb), node(xa, yb), 0.25, "concrete")
                m.add_quad_surface_pressure(name, C_ceil)
                q += 1
    support = set()
    for b in grid.beams:
        on = [(x, y) for (x, y) in names if (b.y0 == b.y1 == y and min(b.x0, b.x1) - 1e-9 <= x <= max(b.x0, b.x1) + 1e-9)
              or (b.x0 == b.x1 == x and min(b.y0, b.y1) - 1e-9 <= y <= max(b.y0, b.y1) + 1e-9)]
        on.sort()
        if b.kind == BEAM_WALL:
            support.update(on)
        else:
            for k, (p, r) in enumerate(zip(on, on[1:])):
                m.add_member(f"M{b.id}_{k}", names[p], names[r], "concrete", "beam")
    for c in grid.columns:
        if not c.is_wall:
            support.add((c.x, c.y))
    for key, name in names.items():
        vertical = key in support
        m.def_support(name, True, True, vertical, False, False, True)
    m.analyze_linear(check_stability=False)
    return {key: m.nodes[names[key]].RxnFZ["Combo 1"] for key in support}


def compare(building):
    res = optimize_building(building, time_limit_s=30)
    lv = res.levels[0]
    grid, a = lv.grid, lv.analysis
    C = building.materials.C_ceil_kN_m2
    rx = fe_reactions(grid, C)
    total_fe = sum(rx.values())
    sign = 1.0 if total_fe > 0 else -1.0
    rx = {k: sign * v for k, v in rx.items()}
    # shares of every support node among the wall beams through it
    walls_at: dict = {}
    for k, b in enumerate(grid.beams):
        if b.kind == BEAM_WALL:
            for p in rx:
                if (b.y0 == b.y1 == p[1] and min(b.x0, b.x1) - 1e-9 <= p[0] <= max(b.x0, b.x1) + 1e-9) or \
                        (b.x0 == b.x1 == p[0] and min(b.y0, b.y1) - 1e-9 <= p[1] <= max(b.y0, b.y1) + 1e-9):
                    walls_at.setdefault(p, []).append(k)
    fe_wall = {}
    for p, ks in walls_at.items():
        for k in ks:
            fe_wall[k] = fe_wall.get(k, 0.0) + rx[p] / len(ks)
    ours_wall = {k: a.beam_load_kN[k] for k, b in enumerate(grid.beams) if b.kind == BEAM_WALL}
    idx = {(c.x, c.y): i for i, c in enumerate(grid.columns)}
    for i, c in enumerate(grid.columns):
        if c.is_wall and a.column_load_kN[i] > 0:
            ks = walls_at.get((c.x, c.y), [])
            for k in ks:
                ours_wall[k] += a.column_load_kN[i] / len(ks)
    pairs = [(ours_wall[k], fe_wall.get(k, 0.0), grid.beams[k].id, "wall") for k in ours_wall]
    pairs += [(a.column_load_kN[idx[p]], rx[p], grid.columns[idx[p]].id, "column")
              for p in rx if p in idx and not grid.columns[idx[p]].is_wall]
    total_ours = a.total_applied_kN
    return total_ours, sign * total_fe, pairs


def within(ratio, bracket):
    return bracket[0] - 0.02 <= ratio <= bracket[1] + 0.02


@pytest.mark.parametrize("boundary", [(0, 0, 12, 12), (0, 0, 18, 10)])
def test_fe_reactions_beside_tributary_loads(boundary):
    b = one_level(boundary)
    total_ours, total_fe, pairs = compare(b)
    area = (boundary[2] - boundary[0]) * (boundary[3] - boundary[1])
    assert total_ours == pytest.approx(area * b.materials.C_ceil_kN_m2, rel=1e-12)
    assert total_fe == pytest.approx(total_ours, rel=1e-6)                  # equilibrium
    assert any(kind == "column" for *_, kind in pairs)
    for ours, fe, eid, kind in pairs:
        assert within(fe / ours, COLUMN_RATIO if kind == "column" else WALL_RATIO), (eid, ours, fe)


def test_fe_reactions_on_a_look_alike(examples):
    b = examples["11_building_A"]
    total_ours, total_fe, pairs = compare(b)
    assert total_fe == pytest.approx(total_ours, rel=1e-6)
    cols = [(o, f) for o, f, _, kind in pairs if kind == "column"]
    walls = [(o, f) for o, f, _, kind in pairs if kind == "wall"]
    assert cols and walls
    assert within(sum(f for _, f in cols) / sum(o for o, _ in cols), COLUMN_RATIO)
    assert within(sum(f for _, f in walls) / sum(o for o, _ in walls), WALL_RATIO)
    assert all(f > 0 for _, f in cols)                                      # columns are compressed

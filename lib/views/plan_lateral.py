"""A Structure plan as masonry, in the Structure tab's words (issue 17 §1–2): what Send to Masonry
makes, and how far the building leans each way before which wall slides or topples.

Pure like the rest of ``lib.views``: the blocks come from
:func:`lib.solvers.masonry.from_building.from_building`, the angles from
:func:`lib.solvers.masonry.tilt.critical_tilt`; this module names what they find by the plan's
own terms — a level, a wall by the side of the building it faces (south is the −y side, north
+y, west −x, east +x), an inner wall, a slab.

Choices, each tested in ``tests/structural/test_structural_lateral.py``:

- The assembly is named after the building, what was sent and its counts
  ("Two-storey house, L0 (24 blocks, 3 openings, 34.0 m³)").
- The whole building is sent with its storeys on slabs ``SLAB_M`` thick (a storey's walls that
  stand over no wall below would otherwise rest on nothing); one level is sent as its walls on
  the ground.
- A wall block faces the side whose neighbourhood is outside the level's envelope: a block of a
  wall along x is the south wall when the point a wall thickness to its −y is outside the
  envelope, the north wall when the one to its +y is; along y, west and east likewise; a wall
  with the envelope on both sides is an inner wall.
- The walls named in a lean are those of the first blocks the tilt lists as moving (the blocks
  of its most loaded joints come first, the blocks resting on them after), by level and side,
  at most two.
"""
from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np
from shapely.geometry import Point

from lib.model import Assembly, Building

SLAB_M = 0.2
#: (label, azimuth in degrees: 0 = +x, 90 = +y) of the four leans of the tilting table
DIRECTIONS = (("+x", 0.0), ("+y", 90.0), ("−x", 180.0), ("−y", 270.0))
COMPASS = {"+x": "east", "+y": "north", "−x": "west", "−y": "south"}
WHOLE = "all"          # the Send to Masonry choice for every storey


@dataclass(frozen=True)
class MadeAssembly:
    """What Send to Masonry made: the assembly and its counts."""

    assembly: Assembly
    what: str                 # "L0", or "all 2 storeys on 0.2 m slabs"
    n_blocks: int
    n_openings: int
    volume_m3: float

    def sentence(self) -> str:
        """ "L0: 38 blocks, 4 openings, 19.2 m³" """
        return (f"{self.what}: {_counted(self.n_blocks, 'block')}, {_counted(self.n_openings, 'opening')}, "
                f"{self.volume_m3:.1f} m³")


def _counted(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def block_volume_m3(block) -> float:
    """Volume of a block (m³), by its faces (a box's is its three edges' product)."""
    from lib.solvers.masonry.geometry import volume_centroid
    vol, _ = volume_centroid(np.array(block.vertices, float), block.faces)
    return abs(float(vol))


def make_assembly(building: Building, choice: Optional[str] = WHOLE) -> MadeAssembly:
    """The masonry blocks of one level (``choice`` a level id) or of the whole building (``WHOLE``).

    Raises ValueError in plain words when the plan cannot be made into blocks (the conversion's
    own reasons: an unknown level, a projection whose slab is not one block).

    Examples
    --------
    >>> from lib.model import Level
    >>> b = Building(levels=(Level("L0", 3.0, (0.0, 0.0, 8.0, 5.0)),))
    >>> made = make_assembly(b, "L0")
    >>> made.sentence()    # 2 × (8 + 5) m of 0.25 m wall, 3 m high
    'L0: 4 blocks, 0 openings, 19.5 m³'
    """
    from lib.solvers.masonry.from_building import from_building
    whole = choice in (None, WHOLE)
    if whole:
        a = from_building(building, all_levels=True, slabs_m=SLAB_M)
        n = len(building.levels)
        what = f"all {n} storeys on {SLAB_M:g} m slabs" if n > 1 else f"{building.levels[0].id} on a {SLAB_M:g} m slab"
        openings = sum(len(lv.openings) for lv in building.levels)
    else:
        a = from_building(building, level=choice)
        what = choice
        openings = len(next(lv for lv in building.levels if lv.id == choice).openings)
    free = [b for b in a.blocks if not b.support]
    made = MadeAssembly(a, what, len(free), openings, sum(block_volume_m3(b) for b in free))
    # the name says what was made, so the Masonry tab's verdict says it too ("…, L0 (38 blocks,
    # 4 openings, 19.2 m³): stands"), not only the message shown as it opens
    counts = made.sentence().split(": ", 1)[1]
    return replace(made, assembly=replace(a, name=f"{building.name or 'Building'}, {what} ({counts})"))


# ---- naming blocks by the plan's walls ---------------------------------------------------------
def _level_of(block_id: str, level_ids) -> Optional[str]:
    best = None
    for lid in level_ids:
        if block_id.startswith(lid + "_") and (best is None or len(lid) > len(best)):
            best = lid
    return best


def block_walls(building: Building, assembly: Assembly) -> dict:
    """``{block id: (level id, side)}`` with side "south", "north", "west", "east", "inner" or
    "slab" (see the module docstring); the ground and blocks of no level are left out."""
    T = building.materials.wall_thickness_m
    levels = {lv.id: lv for lv in building.levels}
    envelopes = {}
    out = {}
    for b in assembly.blocks:
        if b.support:
            continue
        lid = _level_of(b.id, levels)
        if lid is None:
            continue
        if b.id[len(lid) + 1:].startswith("slab"):
            out[b.id] = (lid, "slab")
            continue
        if lid not in envelopes:
            envelopes[lid] = levels[lid].envelope()
        env = envelopes[lid]
        xs, ys, _ = zip(*b.vertices)
        cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
        dx, dy = max(xs) - min(xs), max(ys) - min(ys)
        along_x = abs(dy - T) < 1e-6 and (abs(dx - T) > 1e-6 or dx > dy)
        if along_x:
            outside = [s for s, p in (("south", (cx, cy - T)), ("north", (cx, cy + T))) if not env.covers(Point(p))]
        else:
            outside = [s for s, p in (("west", (cx - T, cy)), ("east", (cx + T, cy))) if not env.covers(Point(p))]
        out[b.id] = (lid, outside[0] if len(outside) == 1 else "inner")
    return out


def _walls_words(groups, many_levels: bool) -> str:
    """ "the south wall", "the L1 north and east walls", "the walls of L0" from [(level, side), …]."""
    by_level: dict = {}
    for lid, side in groups:
        by_level.setdefault(lid, []).append(side)
    parts = []
    for lid, sides in by_level.items():
        where = f"{lid} " if many_levels else ""
        walls = [s for s in sides if s not in ("slab", "inner")]
        if len(walls) >= 3:
            parts.append(f"the walls of {lid}" if many_levels else "the walls")
            continue
        words = []
        if walls:
            words.append(f"the {where}{' and '.join(walls)} wall{'s' if len(walls) > 1 else ''}")
        if "inner" in sides:
            words.append(f"an {where}inner wall")
        if "slab" in sides:
            words.append(f"the {where}slab")
        parts.append(" and ".join(words))
    return ", ".join(parts[:-1]) + (" and " if len(parts) > 1 else "") + parts[-1] if parts else ""


def moving_walls(building: Building, assembly: Assembly, block_ids, first: int = 4, most: int = 2) -> tuple:
    """The (level, side) groups of the first ``first`` of ``block_ids``, in the order they come,
    at most ``most`` of them.

    :func:`lib.solvers.masonry.tilt.critical_tilt` lists the blocks of the joints loaded most in
    tension or at their friction limit first (the most loaded joint's blocks at the head), then
    every block that rests on them: so the head of the list says which wall goes first, the
    tail only what it takes with it.
    """
    walls = block_walls(building, assembly)
    groups = []
    for b in list(block_ids)[:first]:
        g = walls.get(b)
        if g is not None and g not in groups:
            groups.append(g)
    return tuple(groups[:most])


def lean_sentence(building: Building, assembly: Assembly, label: str, result: dict) -> str:
    """ "leans 8.1° toward +x (east; 0.14 g) before the south wall topples" for one tilt result."""
    if result["mode"] == "none":
        return f"stands however far it leans toward {label} ({COMPASS[label]}; up to {result['critical_tilt_deg']:g}°)"
    groups = moving_walls(building, assembly, result["blocks"])
    ids = [lv.id for lv in building.levels]
    storeys = {_level_of(b.id, ids) for b in assembly.blocks if not b.support} - {None}
    who = _walls_words(groups, len(storeys) > 1) or "it"
    many = len(groups) > 1 or who.startswith("the walls") or " walls" in who
    verb = {"sliding": "slide" if many else "slides", "toppling": "topple" if many else "topples",
            "mixed": "slide and topple" if many else "slides and topples"}[result["mode"]]
    return (f"leans {result['critical_tilt_deg']:.1f}° toward {label} ({COMPASS[label]}; "
            f"{result['critical_acceleration_g']:.2f} g) before {who} {verb}")


# ---- the tilting table, four ways --------------------------------------------------------------
@dataclass(frozen=True)
class LateralResult:
    """The tilting table of a building toward +x, +y, −x and −y.

    ``leans`` holds ``(label, tilt result dict, sentence)`` per direction done, in the order of
    :data:`DIRECTIONS`; ``status`` is "done", "cancelled" (the directions before Cancel) or
    "failed" (``message`` says why: an assembly that does not stand upright has no lean).
    """

    made: MadeAssembly
    leans: tuple = ()
    status: str = "done"
    message: str = ""
    seconds: float = 0.0
    building: Optional[Building] = field(default=None, compare=False, repr=False)

    def least(self):
        """(label, result, sentence) of the smallest critical angle, or None."""
        return min(self.leans, key=lambda x: x[1]["critical_tilt_deg"]) if self.leans else None


def lateral_tilts(building: Building, choice: Optional[str] = WHOLE, tolerance_deg: float = 0.05,
                  progress=None, cancel=None) -> LateralResult:
    """Lean gravity toward +x, +y, −x and −y in turn (:func:`critical_tilt` on the blocks of
    :func:`make_assembly`) and say what falls first each way.

    ``progress(fraction, message)`` hears of every bisection step; ``cancel`` (a
    ``threading.Event``) stops it between LP solves with the directions done so far.
    """
    from lib.solvers.masonry.analysis import AssemblyError
    from lib.solvers.masonry.tilt import TiltCancelled, critical_tilt
    t0 = time.perf_counter()
    made = make_assembly(building, choice)
    leans = []
    n = len(DIRECTIONS)
    for k, (label, azimuth) in enumerate(DIRECTIONS):
        def step(fraction, message="", k=k, label=label):
            if progress is not None:
                progress((k + min(max(fraction, 0.0), 1.0)) / n, f"toward {label}: {message}")
        try:
            r = critical_tilt(made.assembly, azimuth, tolerance_deg, cancel=cancel, progress=step)
        except TiltCancelled:
            return LateralResult(made, tuple(leans), "cancelled", f"cancelled after {len(leans)} of {n} directions",
                                 time.perf_counter() - t0, building)
        except AssemblyError as exc:
            return LateralResult(made, tuple(leans), "failed", str(exc), time.perf_counter() - t0, building)
        if not math.isfinite(r["critical_tilt_deg"]):
            return LateralResult(made, tuple(leans), "failed", f"the lean toward {label} came out undefined",
                                 time.perf_counter() - t0, building)
        leans.append((label, r, lean_sentence(building, made.assembly, label, r)))
    return LateralResult(made, tuple(leans), "done", "", time.perf_counter() - t0, building)

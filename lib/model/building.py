"""The ``Building`` document: a multi-storey masonry plan made of rectangular templates.

Following Steiner et al. 2016 (§3.1), every member of a level is an axis-aligned
rectangle ``[x0, y0, x1, y1]`` in metres, x to the east and y to the north: the main
boundary, projections jutting out of it, rooms, straight one-way stairs, voids, and
openings (doors and windows) sitting on a wall of the envelope. ``levels[0]`` is the
ground floor.

Choices the paper leaves open:

- A stair's run direction is one of ``+x, -x, +y, -y`` (the way a person walks up), and
  ``landing_ratio`` is the fraction of the storey height reached at the landing (0.5 is a
  half landing). Plan lengths of the two panels follow from it at a constant slope; the
  Structure tool's rules check them.
- An opening names its ``host`` (``"boundary"``, or the id of a projection or room on the
  same level) and the ``side`` of that rectangle (``south`` is y0, ``north`` y1, ``west`` x0,
  ``east`` x1); ``offset_m`` is the distance from the side's west or south end to the
  opening's near edge.
- Table 2 varies only ``C_col`` between the floors of building D, so a level may carry its
  own ``C_col_kN``; every other constant is the building's.
- ``columns`` and ``beams`` are structural members the designer (or an accepted
  stabilization, Steiner §5) added to a level: real columns at points and real beams
  between two points, in metres. The derived grid (walls, wall columns, slabs) is not
  stored; it follows from the plan and these members.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Iterator, Optional

from ._document import Document
from ._read import (DocumentError, Fields, fraction_open, identifier, list_of, nonnegative, number, one_of, positive,
                    rect, string, unique_ids)

Rect = tuple[float, float, float, float]
SIDES = ("south", "east", "north", "west")
DIRECTIONS = ("+x", "-x", "+y", "-y")
OPENING_KINDS = ("door", "window")
ELEMENT_KINDS = ("projections", "rooms", "stairs", "voids", "openings", "columns", "beams")
_EPS = 1e-6


def rect_width(r: Rect) -> float:
    return r[2] - r[0]


def rect_depth(r: Rect) -> float:
    return r[3] - r[1]


def rect_area(r: Rect) -> float:
    return (r[2] - r[0]) * (r[3] - r[1])


def side_segment(r: Rect, side: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """The side of a rectangle as a segment running west→east or south→north."""
    x0, y0, x1, y1 = r
    return {"south": ((x0, y0), (x1, y0)), "north": ((x0, y1), (x1, y1)),
            "west": ((x0, y0), (x0, y1)), "east": ((x1, y0), (x1, y1))}[side]


@dataclass(frozen=True)
class Materials:
    """Material constants of Steiner et al. 2016, Table 2 (kN, kN/m², m)."""

    C_col_kN: float = 10000.0
    C_wall_kN_m2: float = 10000.0
    C_concentrate_kN_m2: float = 10000.0
    C_ceil_kN_m2: float = 25.0
    wall_thickness_m: float = 0.25
    preset: Optional[str] = None

    def to_dict(self) -> dict:
        return {"preset": self.preset, "C_col_kN": self.C_col_kN, "C_wall_kN_m2": self.C_wall_kN_m2,
                "C_concentrate_kN_m2": self.C_concentrate_kN_m2, "C_ceil_kN_m2": self.C_ceil_kN_m2,
                "wall_thickness_m": self.wall_thickness_m}

    @classmethod
    def from_dict(cls, data, path: str = "materials") -> "Materials":
        f = Fields(data, path)
        out = cls(C_col_kN=f.get("C_col_kN", positive, cls.C_col_kN),
                  C_wall_kN_m2=f.get("C_wall_kN_m2", positive, cls.C_wall_kN_m2),
                  C_concentrate_kN_m2=f.get("C_concentrate_kN_m2", positive, cls.C_concentrate_kN_m2),
                  C_ceil_kN_m2=f.get("C_ceil_kN_m2", positive, cls.C_ceil_kN_m2),
                  wall_thickness_m=f.get("wall_thickness_m", positive, cls.wall_thickness_m),
                  preset=f.get("preset", one_of(*MATERIAL_PRESETS), None))
        f.done()
        return out


# Steiner et al. 2016, Table 2. "20k" is 20 000. Building D's C_col is given per floor
# (floor 0 is the ground floor); the building value is its ground-floor value.
MATERIAL_PRESETS: dict[str, Materials] = {
    "A": Materials(20000.0, 20000.0, 10000.0, 25.0, 0.25, "A"),
    "B": Materials(10000.0, 10000.0, 10000.0, 25.0, 0.25, "B"),
    "C": Materials(20000.0, 10000.0, 10000.0, 25.0, 0.25, "C"),
    "D": Materials(5800.0, 20000.0, 20000.0, 25.0, 0.25, "D"),
}
PRESET_LEVEL_C_COL_KN: dict[str, tuple[float, ...]] = {"D": (5800.0, 4800.0, 4800.0, 2100.0)}


@dataclass(frozen=True)
class _RectElement:
    """An element that is only an id and a rectangle."""

    id: str
    rect: Rect

    def to_dict(self) -> dict:
        return {"id": self.id, "rect": list(self.rect)}

    @classmethod
    def from_dict(cls, data, path: str):
        f = Fields(data, path)
        out = cls(f.get("id", identifier), f.get("rect", rect))
        f.done()
        return out


@dataclass(frozen=True)
class Projection(_RectElement):
    """A part of the envelope jutting out of the boundary (§3.1)."""


@dataclass(frozen=True)
class Room:
    id: str
    rect: Rect
    name: str = ""

    def to_dict(self) -> dict:
        return {"id": self.id, "name": self.name, "rect": list(self.rect)}

    @classmethod
    def from_dict(cls, data, path: str) -> "Room":
        f = Fields(data, path)
        out = cls(f.get("id", identifier), f.get("rect", rect), f.get("name", string, ""))
        f.done()
        return out


@dataclass(frozen=True)
class Stair:
    """A straight one-way stair: two panels and a landing inside ``rect``."""

    id: str
    rect: Rect
    direction: str = "+y"
    landing_ratio: float = 0.5

    @property
    def width_m(self) -> float:
        """Width across the run (the stair rule caps it at 1.5 m)."""
        return rect_depth(self.rect) if self.direction in ("+x", "-x") else rect_width(self.rect)

    @property
    def run_m(self) -> float:
        return rect_width(self.rect) if self.direction in ("+x", "-x") else rect_depth(self.rect)

    def to_dict(self) -> dict:
        return {"id": self.id, "rect": list(self.rect), "direction": self.direction,
                "landing_ratio": self.landing_ratio}

    @classmethod
    def from_dict(cls, data, path: str) -> "Stair":
        f = Fields(data, path)
        out = cls(f.get("id", identifier), f.get("rect", rect), f.get("direction", one_of(*DIRECTIONS), "+y"),
                  f.get("landing_ratio", fraction_open, 0.5))
        f.done()
        return out


@dataclass(frozen=True)
class Void(_RectElement):
    """An opening in the floor of this level (above a stair of the level below)."""


@dataclass(frozen=True)
class Column:
    """A real column added to a level, at (x, y) in metres."""

    id: str
    x: float
    y: float

    def to_dict(self) -> dict:
        return {"id": self.id, "x": self.x, "y": self.y}

    @classmethod
    def from_dict(cls, data, path: str) -> "Column":
        f = Fields(data, path)
        out = cls(f.get("id", identifier), f.get("x", number), f.get("y", number))
        f.done()
        return out


@dataclass(frozen=True)
class Beam:
    """A real beam added to a level, from (x0, y0) to (x1, y1) in metres."""

    id: str
    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def length_m(self) -> float:
        return ((self.x1 - self.x0) ** 2 + (self.y1 - self.y0) ** 2) ** 0.5

    def to_dict(self) -> dict:
        return {"id": self.id, "x0": self.x0, "y0": self.y0, "x1": self.x1, "y1": self.y1}

    @classmethod
    def from_dict(cls, data, path: str) -> "Beam":
        f = Fields(data, path)
        out = cls(f.get("id", identifier), *(f.get(k, number) for k in ("x0", "y0", "x1", "y1")))
        f.done()
        if out.length_m <= _EPS:
            raise DocumentError(f"{path}.x1", f"beam {out.id!r} has zero length")
        if abs(out.x1 - out.x0) > _EPS and abs(out.y1 - out.y0) > _EPS:
            # the structural grid of Steiner §4 is orthogonal, like the rectangular plan it follows
            raise DocumentError(f"{path}.x1", f"beam {out.id!r} is diagonal; beams run east-west or north-south")
        return out


@dataclass(frozen=True)
class Opening:
    """A door or window on one side of the boundary, a projection or a room."""

    id: str
    kind: str
    host: str
    side: str
    offset_m: float
    width_m: float
    height_m: float
    sill_m: float = 0.0

    def to_dict(self) -> dict:
        return {"id": self.id, "kind": self.kind, "host": self.host, "side": self.side,
                "offset_m": self.offset_m, "width_m": self.width_m, "height_m": self.height_m,
                "sill_m": self.sill_m}

    @classmethod
    def from_dict(cls, data, path: str) -> "Opening":
        f = Fields(data, path)
        kind = f.get("kind", one_of(*OPENING_KINDS))
        out = cls(f.get("id", identifier), kind, f.get("host", identifier), f.get("side", one_of(*SIDES)),
                  f.get("offset_m", nonnegative), f.get("width_m", positive), f.get("height_m", positive),
                  f.get("sill_m", nonnegative, 0.0 if kind == "door" else 0.9))
        f.done()
        return out

    def segment(self, host_rect: Rect) -> tuple[tuple[float, float], tuple[float, float]]:
        """The opening's span as a segment on its host's side, in metres."""
        (ax, ay), (bx, by) = side_segment(host_rect, self.side)
        if ay == by:
            return (ax + self.offset_m, ay), (ax + self.offset_m + self.width_m, ay)
        return (ax, ay + self.offset_m), (ax, ay + self.offset_m + self.width_m)


@dataclass(frozen=True)
class Level:
    id: str
    height_m: float
    boundary: Rect
    projections: tuple[Projection, ...] = ()
    rooms: tuple[Room, ...] = ()
    stairs: tuple[Stair, ...] = ()
    voids: tuple[Void, ...] = ()
    openings: tuple[Opening, ...] = ()
    columns: tuple[Column, ...] = ()
    beams: tuple[Beam, ...] = ()
    C_col_kN: Optional[float] = None

    def elements(self) -> Iterator[tuple[str, object]]:
        """(kind, element) for every element of the level, boundary excluded."""
        for kind in ELEMENT_KINDS:
            for el in getattr(self, kind):
                yield kind, el

    def host_rect(self, host: str) -> Optional[Rect]:
        if host == "boundary":
            return self.boundary
        for el in (*self.projections, *self.rooms):
            if el.id == host:
                return el.rect
        return None

    def envelope(self):
        """The outline (boundary ∪ projections) as a shapely geometry."""
        from shapely.geometry import box
        from shapely.ops import unary_union
        return unary_union([box(*self.boundary), *[box(*p.rect) for p in self.projections]])

    def to_dict(self) -> dict:
        return {"id": self.id, "height_m": self.height_m, "boundary": list(self.boundary),
                "C_col_kN": self.C_col_kN,
                **{kind: [el.to_dict() for el in getattr(self, kind)] for kind in ELEMENT_KINDS}}

    @classmethod
    def from_dict(cls, data, path: str) -> "Level":
        f = Fields(data, path)
        out = cls(id=f.get("id", identifier), height_m=f.get("height_m", positive),
                  boundary=f.get("boundary", rect),
                  projections=_items(f, "projections", Projection), rooms=_items(f, "rooms", Room),
                  stairs=_items(f, "stairs", Stair), voids=_items(f, "voids", Void),
                  openings=_items(f, "openings", Opening), columns=_items(f, "columns", Column),
                  beams=_items(f, "beams", Beam), C_col_kN=f.get("C_col_kN", positive, None))
        f.done()
        out._check(path)
        return out

    def _check(self, path: str) -> None:
        envelope = self.envelope().buffer(_EPS, join_style=2)
        from shapely.geometry import box
        for kind in ("rooms", "stairs", "voids"):
            for i, el in enumerate(getattr(self, kind)):
                if not envelope.covers(box(*el.rect)):
                    raise DocumentError(f"{path}.{kind}[{i}].rect",
                                        f"{kind[:-1]} {el.id!r} lies outside the boundary and projections")
        from shapely.geometry import LineString, Point
        for i, c in enumerate(self.columns):
            if not envelope.covers(Point(c.x, c.y)):
                raise DocumentError(f"{path}.columns[{i}]", f"column {c.id!r} lies outside the boundary and projections")
        for i, bm in enumerate(self.beams):
            if not envelope.covers(LineString([(bm.x0, bm.y0), (bm.x1, bm.y1)])):
                raise DocumentError(f"{path}.beams[{i}]", f"beam {bm.id!r} runs outside the boundary and projections")
        for i, op in enumerate(self.openings):
            host = self.host_rect(op.host)
            where = f"{path}.openings[{i}]"
            if host is None:
                raise DocumentError(f"{where}.host", f"no boundary, projection or room {op.host!r} on this level")
            (ax, ay), (bx, by) = side_segment(host, op.side)
            length = abs(bx - ax) + abs(by - ay)
            if op.offset_m + op.width_m > length + _EPS:
                raise DocumentError(f"{where}.width_m", f"opening runs past the end of its {length:g} m wall "
                                    f"(offset {op.offset_m:g} + width {op.width_m:g})")
            if op.sill_m + op.height_m > self.height_m + _EPS:
                raise DocumentError(f"{where}.height_m", f"opening is taller than the {self.height_m:g} m storey")


def _items(f: Fields, key: str, cls):
    return f.get(key, list_of(cls.from_dict), ())


@dataclass(frozen=True)
class Building(Document, type_name="building"):
    """A multi-storey plan; ``levels[0]`` is the ground floor."""

    levels: tuple[Level, ...]
    materials: Materials = field(default_factory=Materials)
    name: str = ""

    # ---- JSON (the envelope, to_json and from_json are Document's) --------------------
    @property
    def __data__(self) -> dict:
        return {"name": self.name, "materials": self.materials.to_dict(), "levels": [lv.to_dict() for lv in self.levels]}

    @classmethod
    def __from_data__(cls, f: Fields) -> "Building":
        return cls(levels=f.get("levels", list_of(Level.from_dict, min_len=1)),
                   materials=f.get("materials", Materials.from_dict, Materials()),
                   name=f.get("name", string, ""))

    def _check(self) -> None:
        seen: dict[str, str] = {}
        for i, lv in enumerate(self.levels):
            unique_ids([(lv.id, f"levels[{i}].id")], seen)
            for kind in ELEMENT_KINDS:
                unique_ids(((el.id, f"levels[{i}].{kind}[{j}].id") for j, el in enumerate(getattr(lv, kind))), seen)
        if "boundary" in seen:
            raise DocumentError(seen["boundary"], "the id 'boundary' is reserved for the level's boundary")

    # ---- queries and edits (each edit returns a new Building) -------------------------
    def ids(self) -> set[str]:
        out = {lv.id for lv in self.levels}
        for lv in self.levels:
            out.update(el.id for _, el in lv.elements())
        return out

    def new_id(self, prefix: str) -> str:
        taken = self.ids()
        n = 1
        while f"{prefix}{n}" in taken:
            n += 1
        return f"{prefix}{n}"

    def find(self, element_id: str) -> Optional[tuple[int, str, object]]:
        """(level index, kind, element) of an element id, or None."""
        for i, lv in enumerate(self.levels):
            for kind, el in lv.elements():
                if el.id == element_id:
                    return i, kind, el
        return None

    def with_level(self, index: int, level: Level) -> "Building":
        levels = list(self.levels)
        levels[index] = level
        return replace(self, levels=tuple(levels))

    def with_element(self, level_index: int, kind: str, element) -> "Building":
        """Add ``element`` to a level, or replace the element with the same id."""
        lv = self.levels[level_index]
        items = list(getattr(lv, kind))
        for j, el in enumerate(items):
            if el.id == element.id:
                items[j] = element
                break
        else:
            items.append(element)
        return self.with_level(level_index, replace(lv, **{kind: tuple(items)}))

    def without_element(self, element_id: str) -> "Building":
        """Remove an element (and openings hosted by it)."""
        found = self.find(element_id)
        if found is None:
            return self
        i, kind, _ = found
        lv = self.levels[i]
        lv = replace(lv, **{kind: tuple(el for el in getattr(lv, kind) if el.id != element_id)})
        lv = replace(lv, openings=tuple(op for op in lv.openings if op.host != element_id))
        return self.with_level(i, lv)

    def validated(self) -> "Building":
        """Re-run every document check (after an edit); raises DocumentError."""
        return Building.from_dict(self.to_dict())


def materials_preset(name: str) -> Materials:
    """Table 2 constants of building ``name`` (A–D)."""
    try:
        return MATERIAL_PRESETS[name]
    except KeyError:
        raise DocumentError("materials.preset", f"expected one of {', '.join(MATERIAL_PRESETS)}, got {name!r}") from None


def apply_preset(building: Building, name: str) -> Building:
    """The building with Table 2's constants for ``name``, per-floor C_col included."""
    mats = materials_preset(name)
    per_level = PRESET_LEVEL_C_COL_KN.get(name, ())
    levels = tuple(replace(lv, C_col_kN=per_level[i] if i < len(per_level) else None)
                   for i, lv in enumerate(building.levels))
    return replace(building, materials=mats, levels=levels)

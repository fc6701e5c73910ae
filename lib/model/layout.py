"""The precast ``Layout`` document: rooms of a program placed on its outline (Liu et al. 2013, §4–§5).

A layout carries its program, the outline (width, depth in metres) and one ``PlacedRoom`` per
room of the program. Each room owns disjoint axis-aligned rectangles (``parts``): usually one,
two or more when regeneration (§5.3) leaves it L-shaped. On every storey the rooms tile the
outline with no gap and no overlap.

JSON::

    {"schema": 1, "type": "layout", "outline_m": [12, 9], "program": {...},
     "rooms": [{"name": "living", "kind": "living", "storey": 0, "parts": [[0, 0, 6, 4.5]],
                "target_m2": 27}, ...]}

``rect`` (the bounding rectangle) and ``area_m2`` are written for readers and ignored on
reading: ``parts`` is the truth. The Precast command line's result JSON (``"type":
"precast-layout"`` or none, with walls, cuts and timings beside the rooms) is read as a layout
too; its extra fields are results, not layout, and are skipped. ``"type": "layout"`` is strict.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Iterable

import numpy as np

from ._document import Document
from ._read import DocumentError, Fields, fixed, header, list_of, number, positive, size2, string
from ._sub import sub_document
from .program import Program

Rect = tuple[float, float, float, float]
EPS_M = 1e-6
NO_ROOM = -1


def rect_area(r: Rect) -> float:
    return (r[2] - r[0]) * (r[3] - r[1])


def bbox(parts: Iterable[Rect]) -> Rect:
    parts = list(parts)
    return (min(p[0] for p in parts), min(p[1] for p in parts),
            max(p[2] for p in parts), max(p[3] for p in parts))


@dataclass(frozen=True)
class PlacedRoom:
    """A room of the program placed on its storey.

    Parameters
    ----------
    name, kind : str
        As in the program.
    storey : int
        0 is the ground floor.
    parts : tuple of Rect
        Disjoint rectangles ``(x0, y0, x1, y1)`` in metres whose union is the room.
    target_m2 : float
        The area the optimization aims for (m²): the program's area, changed by wall moves.
    """

    name: str
    kind: str
    storey: int
    parts: tuple[Rect, ...]
    target_m2: float

    @property
    def rect(self) -> Rect:
        """Bounding rectangle (the room's proxy, §5.2)."""
        return bbox(self.parts)

    @property
    def area_m2(self) -> float:
        return float(sum(rect_area(p) for p in self.parts))

    @property
    def is_rectangle(self) -> bool:
        return abs(rect_area(self.rect) - self.area_m2) <= 1e-9 * max(1.0, self.area_m2)

    def to_dict(self) -> dict:
        return {"name": self.name, "kind": self.kind, "storey": self.storey,
                "rect": [round(v, 6) for v in self.rect],
                "parts": [[round(v, 6) for v in p] for p in self.parts],
                "area_m2": round(self.area_m2, 6), "target_m2": round(self.target_m2, 6)}


def _part(value, path: str) -> Rect:
    x0, y0, x1, y1 = fixed(number, 4, "x0, y0, x1, y1")(value, path)
    if not (x1 > x0 and y1 > y0):
        raise DocumentError(path, f"expected x0 < x1 and y0 < y1, got {[x0, y0, x1, y1]}")
    return (x0, y0, x1, y1)


def _placed_room(data, path: str, program: Program, outline: tuple[float, float]) -> PlacedRoom:
    f = Fields(data, path, "a placed room (an object)")
    name = f.get("name", string)
    try:
        spec = program.room(name)
    except KeyError:
        raise DocumentError(f.sub("name"), f"no room named {name!r} in the layout's program") from None
    if f.has("parts"):
        parts = f.get("parts", list_of(_part, min_len=1, max_len=64))
        f.get("rect", lambda v, p: v, None)
    else:
        parts = (f.get("rect", _part),)
    W, H = outline
    for j, p in enumerate(parts):
        if p[0] < -EPS_M or p[1] < -EPS_M or p[2] > W + EPS_M or p[3] > H + EPS_M:
            raise DocumentError(f"{f.sub('parts')}[{j}]", f"{list(p)} leaves the {W:g} × {H:g} m outline")
    target = f.get("target_m2", positive, spec.area_m2)
    kind = f.get("kind", string, spec.kind)
    if kind != spec.kind:
        raise DocumentError(f.sub("kind"), f"expected {spec.kind!r} as in the program, got {kind!r}")
    storey = f.get("storey", lambda v, p: v, spec.storey)
    if storey != spec.storey:
        raise DocumentError(f.sub("storey"), f"expected storey {spec.storey} as in the program, got {storey!r}")
    f.get("area_m2", number, None)  # derived from the parts
    f.done()
    return PlacedRoom(spec.name, spec.kind, spec.storey, tuple(parts), float(target))


def _tiles(rooms: list[PlacedRoom], outline: tuple[float, float]) -> bool:
    """Whether the rooms cover every cell of the grid of their vertices exactly once."""
    W, H = outline

    def coords(values):
        v = np.sort(np.asarray(values, dtype=float))
        return v[np.concatenate([[True], np.diff(v) > 1e-7])]
    xs = coords([0.0, W, *(v for r in rooms for p in r.parts for v in (p[0], p[2]))])
    ys = coords([0.0, H, *(v for r in rooms for p in r.parts for v in (p[1], p[3]))])
    count = np.zeros((len(xs) - 1, len(ys) - 1), dtype=int)
    cx, cy = 0.5 * (xs[:-1] + xs[1:]), 0.5 * (ys[:-1] + ys[1:])
    for r in rooms:
        for p in r.parts:
            count[np.ix_((cx > p[0]) & (cx < p[2]), (cy > p[1]) & (cy < p[3]))] += 1
    return bool((count == 1).all())


@dataclass(frozen=True)
class Layout(Document, type_name="layout"):
    """Rooms of a program placed on the outline, storey by storey."""

    program: Program
    outline_m: tuple[float, float]
    rooms: tuple[PlacedRoom, ...]

    def room(self, name: str) -> PlacedRoom:
        for r in self.rooms:
            if r.name == name:
                return r
        raise KeyError(name)

    def index(self, name: str) -> int:
        for i, r in enumerate(self.rooms):
            if r.name == name:
                return i
        raise KeyError(name)

    def storey_rooms(self, storey: int) -> list[int]:
        return [i for i, r in enumerate(self.rooms) if r.storey == storey]

    def with_rooms(self, rooms) -> "Layout":
        return replace(self, rooms=tuple(rooms))

    @property
    def name(self) -> str:
        return self.program.name

    @property
    def __data__(self) -> dict:
        return {"outline_m": list(self.outline_m), "rooms": [r.to_dict() for r in self.rooms],
                "program": self.program.to_dict()}

    @classmethod
    def from_dict(cls, data) -> "Layout":
        """Read a layout written by :meth:`to_dict`, or a Precast result (CLI ``layout`` verb).

        The one document that replaces :meth:`Document.from_dict`: a Precast result has another
        type tag (or none) and carries results beside the layout, which are skipped.
        """
        is_result = isinstance(data, dict) and data.get("type") != "layout"
        if is_result:
            f = Fields(data, "", "a layout document (a JSON object)")
            f.get("schema", lambda v, p: v, None)
            f.get("type", string, None)
        else:
            f = header(data, "layout")
        if f.data.get("program") is None:
            raise DocumentError("program", "a layout must carry its program (the Precast tab and the "
                                "command line's layout verb write it)")
        program = f.get("program", sub_document(Program.from_dict))
        outline = f.get("outline_m", size2, program.outline_m)
        if outline is None:
            raise DocumentError("outline_m", "required field is missing (the program has no outline either)")
        rooms = f.get("rooms", list_of(lambda v, p: _placed_room(v, p, program, outline)))
        if not is_result:  # a result carries walls, cuts, timings…: results, not layout
            f.done()
        seen: dict[str, int] = {}
        for i, r in enumerate(rooms):
            if r.name in seen:
                raise DocumentError(f"rooms[{i}].name", f"room {r.name!r} is placed twice (also rooms[{seen[r.name]}])")
            seen[r.name] = i
        missing = [r.name for r in program.rooms if r.name not in seen]
        if missing:
            raise DocumentError("rooms", f"the layout must place every room of its program exactly once; "
                                f"{', '.join(missing[:5])} {'is' if len(missing) == 1 else 'are'} missing")
        out = cls(program, (float(outline[0]), float(outline[1])), tuple(rooms))
        for s in range(program.storeys):
            if not _tiles([r for r in rooms if r.storey == s], out.outline_m):
                raise DocumentError("rooms", f"storey {s}: rooms must tile the outline with no gap or overlap")
        return out

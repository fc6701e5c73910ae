"""The ``Program`` document: the room program that both layout tools read.

A program lists rooms with target areas (m²) and which rooms must connect; the Precast
tool (Liu et al. 2013) also reads the outline, storeys, the precast panel library and
the cost weights, and the Irregular tool (Hua 2016) reads template sizes and the image
scale. Rooms are referred to by ``name`` (unique); ``id`` defaults to the name.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

from ._read import (DocumentError, Fields, dump_json, fixed, header, identifier, list_of,
                    nonnegative_int, parse_json, positive, positive_int, size2, string, unique_ids)

ROOM_KINDS = ("living", "dining", "kitchen", "bedroom", "study", "bath", "toilet", "laundry", "storage",
              "hall", "entry", "porch", "stair", "balcony", "office", "meeting", "room")


@dataclass(frozen=True)
class ProgramRoom:
    name: str
    area_m2: float
    kind: str = "room"
    storey: int = 0
    width_m: Optional[float] = None
    depth_m: Optional[float] = None
    id: str = ""

    def __post_init__(self):
        if not self.id:
            object.__setattr__(self, "id", self.name)

    def to_dict(self) -> dict:
        return {"id": self.id, "name": self.name, "kind": self.kind, "area_m2": self.area_m2,
                "storey": self.storey, "width_m": self.width_m, "depth_m": self.depth_m}

    @classmethod
    def from_dict(cls, data, path: str) -> "ProgramRoom":
        f = Fields(data, path)
        kind = f.get("kind", string, "room")
        if kind not in ROOM_KINDS:
            raise DocumentError(f.sub("kind"), f"expected one of {', '.join(ROOM_KINDS)}, got {kind!r}")
        out = cls(name=f.get("name", identifier), area_m2=f.get("area_m2", positive), kind=kind,
                  storey=f.get("storey", nonnegative_int, 0), width_m=f.get("width_m", positive, None),
                  depth_m=f.get("depth_m", positive, None), id=f.get("id", identifier, ""))
        f.done()
        return out


@dataclass(frozen=True)
class Weights:
    """λ weights of the Precast proxy cost (Liu et al. 2013, eq. 1)."""

    area: float = 1.0
    aspect: float = 1.0
    boundary: float = 1.0
    precast: float = 1.0

    def to_dict(self) -> dict:
        return {"area": self.area, "aspect": self.aspect, "boundary": self.boundary, "precast": self.precast}

    @classmethod
    def from_dict(cls, data, path: str = "weights") -> "Weights":
        f = Fields(data, path)
        from ._read import nonnegative
        out = cls(*(f.get(k, nonnegative, 1.0) for k in ("area", "aspect", "boundary", "precast")))
        f.done()
        return out


def _pair(value, path):
    return fixed(identifier, 2, "name, name")(value, path)


@dataclass(frozen=True)
class Program:
    rooms: tuple[ProgramRoom, ...]
    adjacency: tuple[tuple[str, str], ...] = ()
    outline_m: Optional[tuple[float, float]] = None
    storeys: int = 1
    panels_m: tuple[float, ...] = (0.6, 0.9, 1.2)
    wall_thickness_m: float = 0.2
    door_m: tuple[float, float] = (0.9, 2.1)
    window_m: tuple[float, float] = (1.2, 1.2)
    scale_m_per_px: float = 0.05
    weights: Weights = field(default_factory=Weights)
    name: str = ""

    def room(self, name: str) -> ProgramRoom:
        for r in self.rooms:
            if r.name == name:
                return r
        raise KeyError(name)

    def to_dict(self) -> dict:
        return {"schema": 1, "type": "program", "name": self.name,
                "outline_m": list(self.outline_m) if self.outline_m else None, "storeys": self.storeys,
                "rooms": [r.to_dict() for r in self.rooms], "adjacency": [list(p) for p in self.adjacency],
                "panels_m": list(self.panels_m), "wall_thickness_m": self.wall_thickness_m,
                "door_m": list(self.door_m), "window_m": list(self.window_m),
                "scale_m_per_px": self.scale_m_per_px, "weights": self.weights.to_dict()}

    def to_json(self) -> str:
        return dump_json(self.to_dict())

    @classmethod
    def from_dict(cls, data) -> "Program":
        f = header(data, "program")
        d = cls.__dataclass_fields__
        out = cls(rooms=f.get("rooms", list_of(ProgramRoom.from_dict, min_len=1)),
                  adjacency=f.get("adjacency", list_of(_pair), ()),
                  outline_m=f.get("outline_m", size2, None),
                  storeys=f.get("storeys", positive_int, 1),
                  panels_m=f.get("panels_m", list_of(positive, min_len=1), d["panels_m"].default),
                  wall_thickness_m=f.get("wall_thickness_m", positive, d["wall_thickness_m"].default),
                  door_m=f.get("door_m", size2, d["door_m"].default),
                  window_m=f.get("window_m", size2, d["window_m"].default),
                  scale_m_per_px=f.get("scale_m_per_px", positive, d["scale_m_per_px"].default),
                  weights=f.get("weights", Weights.from_dict, Weights()),
                  name=f.get("name", string, ""))
        f.done()
        unique_ids((r.name, f"rooms[{i}].name") for i, r in enumerate(out.rooms))
        unique_ids((r.id, f"rooms[{i}].id") for i, r in enumerate(out.rooms))
        names = {r.name for r in out.rooms}
        seen_pairs: dict[frozenset, int] = {}
        for i, (a, b) in enumerate(out.adjacency):
            for j, n in enumerate((a, b)):
                if n not in names:
                    raise DocumentError(f"adjacency[{i}][{j}]", f"no room named {n!r} in rooms")
            if a == b:
                raise DocumentError(f"adjacency[{i}]", f"a room cannot connect to itself ({a!r})")
            key = frozenset((a, b))
            if key in seen_pairs:
                raise DocumentError(f"adjacency[{i}]", f"connection {a!r}–{b!r} is listed twice "
                                    f"(also adjacency[{seen_pairs[key]}])")
            seen_pairs[key] = i
        for i, r in enumerate(out.rooms):
            if r.storey >= out.storeys:
                raise DocumentError(f"rooms[{i}].storey", f"storey {r.storey} does not exist "
                                    f"(the program has {out.storeys}; storeys count from 0)")
        return out

    @classmethod
    def from_json(cls, text) -> "Program":
        return cls.from_dict(parse_json(text))

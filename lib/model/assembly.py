"""The ``Assembly`` document: rigid masonry blocks, supports and cables (Whiting et al. 2012).

Each block is a convex polyhedron: ``vertices`` ``[[x, y, z], ...]`` in metres (z up) and
``faces`` as vertex-index loops, counter-clockwise seen from outside. Blocks marked
``support`` are ground. A cable is a tension-only element between two attachment points;
an end with ``block: null`` is anchored to the ground. Geometric soundness (planar,
convex faces, positive volume) is checked by the Masonry tool, which knows what to say
about it; this module checks structure and numbers.

An assembly made by one of the Masonry tool's generators (its Make panel) keeps how it was
made: ``"generator": {"name": "arch", "params": {"voussoirs": 12, ...}}``, so a saved model
reopens as its parameters. The parameters are finite numbers, booleans or short strings;
which names and values a generator takes is the Masonry tool's to check
(``lib.solvers.masonry.make``). A document whose blocks were edited by hand carries no
generator (the tool drops it, saying so).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from ._document import Document
from ._read import (DocumentError, Fields, boolean, identifier, integer, list_of, nonnegative, number, point3,
                    positive, string, unique_ids)

Point3 = tuple[float, float, float]


@dataclass(frozen=True)
class Block:
    id: str
    vertices: tuple[Point3, ...]
    faces: tuple[tuple[int, ...], ...]
    support: bool = False

    def to_dict(self) -> dict:
        return {"id": self.id, "vertices": [list(v) for v in self.vertices],
                "faces": [list(f) for f in self.faces], "support": self.support}

    @classmethod
    def from_dict(cls, data, path: str) -> "Block":
        f = Fields(data, path)
        bid = f.get("id", identifier)
        vertices = f.get("vertices", list_of(point3, min_len=4))
        faces = f.get("faces", list_of(list_of(integer, min_len=3), min_len=4))
        out = cls(bid, vertices, faces, f.get("support", boolean, False))
        f.done()
        n = len(vertices)
        for i, face in enumerate(faces):
            for j, v in enumerate(face):
                if not 0 <= v < n:
                    raise DocumentError(f"{path}.faces[{i}][{j}]", f"vertex index {v} out of range "
                                        f"(block {bid!r} has {n} vertices)")
            if len(set(face)) != len(face):
                raise DocumentError(f"{path}.faces[{i}]", f"face repeats a vertex in block {bid!r}")
        return out


@dataclass(frozen=True)
class CableEnd:
    point: Point3
    block: Optional[str] = None

    def to_dict(self) -> dict:
        return {"block": self.block, "point": list(self.point)}

    @classmethod
    def from_dict(cls, data, path: str) -> "CableEnd":
        f = Fields(data, path)
        out = cls(f.get("point", point3), f.get("block", identifier, None))
        f.done()
        return out


@dataclass(frozen=True)
class Cable:
    id: str
    start: CableEnd
    end: CableEnd
    weight_kN_m: float = 0.0

    def to_dict(self) -> dict:
        return {"id": self.id, "start": self.start.to_dict(), "end": self.end.to_dict(),
                "weight_kN_m": self.weight_kN_m}

    @classmethod
    def from_dict(cls, data, path: str) -> "Cable":
        f = Fields(data, path)
        out = cls(f.get("id", identifier), f.get("start", CableEnd.from_dict), f.get("end", CableEnd.from_dict),
                  f.get("weight_kN_m", nonnegative, 0.0))
        f.done()
        if out.start.point == out.end.point:
            raise DocumentError(f"{path}.end.point", "a cable needs two different end points")
        return out


def _param_value(value, path: str):
    if isinstance(value, bool):
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return number(value, path)
    if isinstance(value, str):
        if len(value) > 80:
            raise DocumentError(path, "expected a short string (at most 80 characters)")
        return value
    raise DocumentError(path, "expected a number, true/false or a string")


@dataclass(frozen=True)
class Generator:
    """How a generated assembly was made: the generator's ``name`` and its ``params``
    (``(key, value)`` pairs in a fixed order, so the document round-trips exactly)."""

    name: str
    params: tuple[tuple[str, object], ...] = ()

    def to_dict(self) -> dict:
        return {"name": self.name, "params": {k: v for k, v in self.params}}

    def as_dict(self) -> dict:
        return dict(self.params)

    @classmethod
    def from_dict(cls, data, path: str) -> "Generator":
        f = Fields(data, path)
        name = f.get("name", identifier)
        raw = f.get("params", lambda v, p: v, {})
        if not isinstance(raw, dict):
            raise DocumentError(f"{path}.params", "expected an object of parameter names and values")
        params = []
        for k, v in raw.items():
            identifier(k, f"{path}.params")
            params.append((k, _param_value(v, f"{path}.params.{k}")))
        f.done()
        return cls(name, tuple(params))


@dataclass(frozen=True)
class Assembly(Document, type_name="assembly"):
    blocks: tuple[Block, ...]
    cables: tuple[Cable, ...] = ()
    unit_weight_kN_m3: float = 20.0
    friction: float = 0.7
    name: str = ""
    generator: Optional[Generator] = None

    def block(self, block_id: str) -> Block:
        for b in self.blocks:
            if b.id == block_id:
                return b
        raise KeyError(block_id)

    @property
    def __data__(self) -> dict:
        out = {"name": self.name, "unit_weight_kN_m3": self.unit_weight_kN_m3, "friction": self.friction}
        if self.generator is not None:
            out["generator"] = self.generator.to_dict()
        out.update({"blocks": [b.to_dict() for b in self.blocks], "cables": [c.to_dict() for c in self.cables]})
        return out

    @classmethod
    def __from_data__(cls, f: Fields) -> "Assembly":
        return cls(blocks=f.get("blocks", list_of(Block.from_dict, min_len=1)),
                   cables=f.get("cables", list_of(Cable.from_dict), ()),
                   unit_weight_kN_m3=f.get("unit_weight_kN_m3", positive, 20.0),
                   friction=f.get("friction", nonnegative, 0.7),
                   name=f.get("name", string, ""),
                   generator=f.get("generator", Generator.from_dict, None))

    def _check(self) -> None:
        ids = unique_ids((b.id, f"blocks[{i}].id") for i, b in enumerate(self.blocks))
        unique_ids(((c.id, f"cables[{i}].id") for i, c in enumerate(self.cables)), dict(ids))
        for i, c in enumerate(self.cables):
            for end in ("start", "end"):
                b = getattr(c, end).block
                if b is not None and b not in ids:
                    raise DocumentError(f"cables[{i}].{end}.block", f"no block with id {b!r}")

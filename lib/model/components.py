"""Parametric wall components (Hua 2016, §2.3): the Irregular tool's ``ComponentSet`` document.

A designer gives wall components (quadrilateral, L, T, cross, or a straight bar), each with a
position, an orientation and arm lengths, inside a rectangular outline. JSON::

    {"schema": 1, "type": "components", "name": "...", "boundary_m": [x0, y0, x1, y1],
     "components": [{"id": "c1", "kind": "L", "x_m": 3, "y_m": 4, "angle_deg": 0,
                     "lengths_m": [3, 2]}, ...]}

Arms in the component's own frame, rotated by ``angle_deg`` about (x_m, y_m): ``bar`` [a] from
(-a/2, 0) to (a/2, 0); ``L`` [a, b] along +x and +y from the corner; ``T`` [a, b, c] a bar from
(-a, 0) to (b, 0) with a stem of c along -y; ``cross`` [a, b, c, d] along +x, +y, -x, -y;
``quad`` [w, h] the closed outline of a w x h rectangle centred on the point.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ._document import Document
from ._read import DocumentError, Fields, identifier, list_of, number, one_of, positive, rect, string, unique_ids

KINDS = {"bar": 1, "L": 2, "T": 3, "cross": 4, "quad": 2}


@dataclass(frozen=True)
class Component:
    """One parametric wall component: position (m), orientation (degrees CCW) and arm lengths (m)."""

    id: str
    kind: str
    x_m: float
    y_m: float
    angle_deg: float
    lengths_m: tuple[float, ...]

    def segments(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """Wall centre lines in metres, world frame."""
        L = self.lengths_m
        if self.kind == "bar":
            local = [((-L[0] / 2, 0.0), (L[0] / 2, 0.0))]
        elif self.kind == "L":
            local = [((0.0, 0.0), (L[0], 0.0)), ((0.0, 0.0), (0.0, L[1]))]
        elif self.kind == "T":
            local = [((-L[0], 0.0), (L[1], 0.0)), ((0.0, 0.0), (0.0, -L[2]))]
        elif self.kind == "cross":
            local = [((0.0, 0.0), (L[0], 0.0)), ((0.0, 0.0), (0.0, L[1])), ((0.0, 0.0), (-L[2], 0.0)),
                     ((0.0, 0.0), (0.0, -L[3]))]
        else:  # quad
            w, h = L[0] / 2, L[1] / 2
            c = [(-w, -h), (w, -h), (w, h), (-w, h)]
            local = [(c[k], c[(k + 1) % 4]) for k in range(4)]
        a = math.radians(self.angle_deg)
        ca, sa = math.cos(a), math.sin(a)

        def tf(p):
            return (self.x_m + ca * p[0] - sa * p[1], self.y_m + sa * p[0] + ca * p[1])
        return [(tf(p), tf(q)) for p, q in local]

    def to_dict(self) -> dict:
        return {"id": self.id, "kind": self.kind, "x_m": self.x_m, "y_m": self.y_m, "angle_deg": self.angle_deg,
                "lengths_m": list(self.lengths_m)}

    @classmethod
    def from_dict(cls, data, path: str) -> "Component":
        f = Fields(data, path)
        kind = f.get("kind", one_of(*KINDS))
        lengths = f.get("lengths_m", list_of(positive, min_len=1, max_len=4))
        if len(lengths) != KINDS[kind]:
            raise DocumentError(f.sub("lengths_m"), f"a {kind} component has {KINDS[kind]} lengths, got {len(lengths)}")
        out = cls(f.get("id", identifier), kind, f.get("x_m", number), f.get("y_m", number),
                  f.get("angle_deg", number, 0.0), tuple(lengths))
        f.done()
        return out


@dataclass(frozen=True)
class ComponentSet(Document, type_name="components"):
    """Wall components inside a rectangular outline ``boundary_m`` = (x0, y0, x1, y1), metres."""

    boundary_m: tuple[float, float, float, float]
    components: tuple[Component, ...]
    name: str = ""

    @property
    def __data__(self) -> dict:
        return {"name": self.name, "boundary_m": list(self.boundary_m),
                "components": [c.to_dict() for c in self.components]}

    @classmethod
    def __from_data__(cls, f: Fields) -> "ComponentSet":
        return cls(f.get("boundary_m", rect), f.get("components", list_of(Component.from_dict, max_len=200)),
                   f.get("name", string, ""))

    def _check(self) -> None:
        unique_ids((c.id, f"components[{i}].id") for i, c in enumerate(self.components))

    def with_component(self, comp: Component) -> "ComponentSet":
        return replace(self, components=tuple(comp if c.id == comp.id else c for c in self.components))

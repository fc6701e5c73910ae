"""Models made from parameters: the Masonry tab's Make panel, as a pure table of generators.

Each :class:`Maker` names a generator of :mod:`.generators`, the parameters a student sets
(with their ranges, as the panel's sliders show them) and how they become an assembly.
:func:`make` checks the parameters, builds the model and records them in the document
(``Assembly.generator``), so a saved model reopens as its parameters; :func:`still_generated`
says whether a document's blocks are still those its parameters make (a model reshaped or
edited by hand is not, and drops them).

Choices: the arch's thickness is the ratio t/R of the ring's thickness to its centre-line
radius, as the classical minimum-thickness results state it (Milankovitch: 0.1075 for the
continuous semicircle); the span is measured on the centre line. The dome's thickness is
t/R likewise (Heyman: about 0.042 for a continuous hemisphere without hoop tension).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

from lib.model.assembly import Assembly, Generator

from . import generators as g


@dataclass(frozen=True)
class Param:
    """One parameter: ``kind`` "int", "float" or "choice"; ``choices`` for a choice."""

    key: str
    label: str
    kind: str
    default: object
    min: float = 0.0
    max: float = 1.0
    step: float = 1.0
    choices: tuple = ()
    unit: str = ""

    def check(self, value):
        """The value as this parameter takes it, or ValueError with a plain sentence."""
        if self.kind == "choice":
            if value not in self.choices:
                raise ValueError(f"{self.label}: expected one of {', '.join(map(str, self.choices))}, got {value!r}")
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"{self.label}: expected a number, got {value!r}")
        if self.kind == "int":
            if float(value) != int(value):
                raise ValueError(f"{self.label}: expected a whole number, got {value:g}")
            value = int(value)
        else:
            value = float(value)
        if not self.min - 1e-12 <= value <= self.max + 1e-12:
            unit = f" {self.unit}" if self.unit else ""
            raise ValueError(f"{self.label}: {value:g}{unit} is outside {self.min:g}–{self.max:g}{unit}")
        return value


@dataclass(frozen=True)
class Maker:
    name: str
    label: str
    params: tuple
    build: Callable[..., Assembly]

    def defaults(self) -> dict:
        return {p.key: p.default for p in self.params}


def _arch(shape, voussoirs, span_m, thickness_ratio, pointedness, depth_m):
    R = span_m / 2 if shape == "semicircular" else span_m / 2 + pointedness * span_m
    t = thickness_ratio * R
    ground_half = span_m / 2 + t + 0.5
    ground = g.box_block("ground", (-ground_half, -0.1, -0.5), (2 * ground_half, depth_m + 0.2, 0.5), support=True)
    if shape == "semicircular":
        vs = g.arch_voussoirs(voussoirs, span_m / 2, t, depth_m)
    else:
        vs = g.pointed_arch_voussoirs(voussoirs, span_m, t, pointedness, depth_m)
    return g._assembly([ground] + vs, f"{shape} arch of {voussoirs} voussoirs, t/R = {thickness_ratio:g}")


def _arch_on_columns(voussoirs, span_m, thickness_ratio, column_height_m, column_width_m, column_blocks):
    R = span_m / 2
    a = g.arch_on_columns(voussoirs=voussoirs, radius_m=R, thickness_m=thickness_ratio * R,
                          column_blocks=column_blocks, column_height_m=column_height_m,
                          column_width_m=column_width_m)
    return replace(a, name=f"arch of {voussoirs} on columns {column_height_m:g} m high, {column_width_m:g} m wide")


def _barrel(voussoirs, segments, span_m, thickness_ratio, wall_height_m, gap_m):
    R = span_m / 2
    a = g.barrel_vault(voussoirs=voussoirs, segments=segments, radius_m=R, thickness_m=thickness_ratio * R,
                       wall_height_m=wall_height_m, gap_m=gap_m)
    return replace(a, name=f"barrel vault of {segments} x {voussoirs} voussoirs with flying buttresses")


def _dome(meridians, rings, radius_m, thickness_ratio):
    a = g.dome(meridians, rings, radius_m, thickness_ratio * radius_m)
    return replace(a, name=f"dome {meridians} x {rings}, t/R = {thickness_ratio:g}")


def _wall(rows, bricks, bond, openings, opening_bricks, opening_rows):
    return g.wall_with_openings(rows, bricks, bond=bond, openings=openings, opening_bricks=opening_bricks,
                                opening_rows=opening_rows)


def _stack(n, offset_m):
    return replace(g.stack(n=n, offset_m=offset_m), name=f"stack of {n}, offset {offset_m:g} m")


def _t(bar_left_m, bar_right_m, stem_width_m):
    if not (bar_left_m < stem_width_m and bar_right_m > 0.0 and bar_left_m < bar_right_m):
        raise ValueError("the bar must rest on the stem: its left end left of the stem's right side "
                         f"({stem_width_m:g} m) and its right end right of the stem's left side (0 m)")
    return replace(g.t_shape(bar_left_m=bar_left_m, bar_right_m=bar_right_m, stem_width_m=stem_width_m),
                   name=f"T, bar {bar_left_m:g} to {bar_right_m:g} m")


P = Param
MAKERS = {m.name: m for m in (
    Maker("arch", "arch", (
        P("shape", "shape", "choice", "semicircular", choices=("semicircular", "pointed")),
        P("voussoirs", "voussoirs", "int", 12, 3, 40, 1),
        P("span_m", "span", "float", 10.0, 1.0, 30.0, 0.5, unit="m"),
        P("thickness_ratio", "t/R", "float", 0.15, 0.02, 0.5, 0.001),
        P("pointedness", "pointed", "float", 0.25, 0.0, 0.5, 0.05),
        P("depth_m", "depth", "float", 0.5, 0.1, 3.0, 0.1, unit="m")), _arch),
    Maker("arch_on_columns", "arch on columns", (
        P("voussoirs", "voussoirs", "int", 6, 3, 30, 1),
        P("span_m", "span", "float", 4.0, 1.0, 20.0, 0.5, unit="m"),
        P("thickness_ratio", "t/R", "float", 0.2, 0.05, 0.5, 0.01),
        P("column_height_m", "column height", "float", 3.0, 0.5, 10.0, 0.1, unit="m"),
        P("column_width_m", "column width", "float", 0.4, 0.1, 3.0, 0.05, unit="m"),
        P("column_blocks", "column blocks", "int", 3, 1, 10, 1)), _arch_on_columns),
    Maker("barrel_vault", "barrel vault", (
        P("voussoirs", "voussoirs", "int", 8, 3, 24, 1),
        P("segments", "segments", "int", 3, 1, 8, 1),
        P("span_m", "span", "float", 6.0, 2.0, 20.0, 0.5, unit="m"),
        P("thickness_ratio", "t/R", "float", 0.1, 0.03, 0.5, 0.01),
        P("wall_height_m", "wall height", "float", 3.0, 2.6, 10.0, 0.1, unit="m"),
        P("gap_m", "buttress gap", "float", 1.2, 0.2, 4.0, 0.1, unit="m")), _barrel),
    Maker("dome", "dome", (
        P("meridians", "meridians", "int", 16, 4, 32, 1),
        P("rings", "rings", "int", 8, 1, 12, 1),
        P("radius_m", "radius", "float", 5.0, 1.0, 20.0, 0.5, unit="m"),
        P("thickness_ratio", "t/R", "float", 0.1, 0.01, 0.5, 0.005)), _dome),
    Maker("wall", "wall with openings", (
        P("rows", "courses", "int", 8, 1, 30, 1),
        P("bricks", "bricks", "int", 10, 1, 40, 1),
        P("bond", "bond", "choice", "running", choices=("running", "stack")),
        P("openings", "openings", "int", 1, 0, 6, 1),
        P("opening_bricks", "opening width (bricks)", "int", 2, 1, 20, 1),
        P("opening_rows", "opening height (courses)", "int", 4, 1, 29, 1)), _wall),
    Maker("stack", "stack", (
        P("n", "blocks", "int", 8, 1, 30, 1),
        P("offset_m", "offset", "float", 0.17, 0.0, 1.0, 0.01, unit="m")), _stack),
    Maker("t", "T", (
        P("bar_left_m", "bar left end", "float", -1.0, -4.0, 0.5, 0.05, unit="m"),
        P("bar_right_m", "bar right end", "float", 1.2, 0.1, 4.0, 0.05, unit="m"),
        P("stem_width_m", "stem width", "float", 0.6, 0.1, 2.0, 0.05, unit="m")), _t),
)}


def make(name: str, params: dict | None = None) -> Assembly:
    """The assembly generator ``name`` makes from ``params`` (missing ones take their defaults),
    with the parameters recorded in it. Raises ValueError with a plain sentence for an unknown
    generator, an unknown or out-of-range parameter, or parameters that make no model.

    >>> a = make("arch", {"voussoirs": 12, "thickness_ratio": 0.107})
    >>> len(a.blocks), a.generator.name, a.generator.as_dict()["thickness_ratio"]
    (13, 'arch', 0.107)
    """
    maker = MAKERS.get(name)
    if maker is None:
        raise ValueError(f"no generator named {name!r} (there are: {', '.join(MAKERS)})")
    params = dict(params or {})
    unknown = sorted(set(params) - {p.key for p in maker.params})
    if unknown:
        raise ValueError(f"the {maker.label} generator takes no parameter {unknown[0]!r}")
    values = {p.key: p.check(params.get(p.key, p.default)) for p in maker.params}
    assembly = maker.build(**values)
    return replace(assembly, generator=Generator(name, tuple((p.key, values[p.key]) for p in maker.params)))


def still_generated(assembly: Assembly) -> bool:
    """True when ``assembly`` records a generator whose parameters make exactly its blocks and cables."""
    gen = assembly.generator
    if gen is None:
        return False
    try:
        again = make(gen.name, gen.as_dict())
    except ValueError:
        return False
    return again.blocks == assembly.blocks and again.cables == assembly.cables

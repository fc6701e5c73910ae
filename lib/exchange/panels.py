"""Where each precast panel of a cast layout sits (Liu et al. 2013, §6), for drawings and the schedule.

The casting result stores, per piece of a wall layer, how many panels of each width fill it
and the gap left over (:class:`~lib.solvers.precast.fill.Fill`); it does not order them.
The exchange formats place them in one fixed order, the same in the DXF and the CSV: from
the piece's start (west or south end), widest panels first, and the cut panel last,
closing the gap. A cut panel is cut from the narrowest stock panel (the gap is always
narrower than it, §6 (i)).

A layer is a line on its wall face; a panel is drawn as a rectangle from that face to the
wall's centre line, so the two layers of a wall fill its thickness.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from lib.solvers.precast.casting import CastingResult, Piece, cast_layout
from lib.model.layout import Layout


@dataclass(frozen=True)
class PlacedPanel:
    """One panel: its piece, position along the layer (mm) and stock width (mm).

    ``width_mm`` is the panel as built (the cut width for a cut panel); ``stock_mm`` the
    catalogue width it is made from.
    """

    piece: Piece
    layer: str
    index: int
    start_mm: int
    end_mm: int
    stock_mm: int
    is_cut: bool

    @property
    def width_mm(self) -> int:
        return self.end_mm - self.start_mm

    def rect_m(self, half_thickness_mm: int) -> tuple[float, float, float, float]:
        """The panel's plan rectangle (m): along its layer, from the face to the centre line."""
        p = self.piece
        face, centre = p.line_mm, p.line_mm - p.face * half_thickness_mm
        lo, hi = min(face, centre), max(face, centre)
        if p.axis == "x":
            return self.start_mm / 1000, lo / 1000, self.end_mm / 1000, hi / 1000
        return lo / 1000, self.start_mm / 1000, hi / 1000, self.end_mm / 1000


def face_name(piece: Piece) -> str:
    """The wall face a layer lies on: S or N for a wall along x, W or E along y."""
    if piece.axis == "x":
        return "S" if piece.face < 0 else "N"
    return "W" if piece.face < 0 else "E"


def layer_names(pieces, openings, half_thickness_mm: int) -> list[str]:
    """The name of the wall layer each piece belongs to.

    Pieces on one face line belong to one layer when only an opening parts them (§6 (ii):
    an opening splits a layer into pieces filled separately); a wall meeting the face
    starts a new layer. Names are ``S<storey>-<axis><n>``, numbered per storey and axis.
    """
    holes: dict = {}
    for op in openings:   # an opening's line is its wall's centre line
        holes.setdefault((op.storey, op.axis, op.line_mm), []).append((op.offset_mm, op.offset_mm + op.width_mm))
    lines: dict = {}
    for k, p in enumerate(pieces):
        lines.setdefault((p.storey, p.axis, p.line_mm, p.face), []).append(k)
    out = [""] * len(pieces)
    counters: dict = {}
    for (storey, axis, line_mm, face), ks in sorted(lines.items()):
        centre = line_mm - face * half_thickness_mm
        spans = holes.get((storey, axis, centre), [])
        prev = None
        for k in sorted(ks, key=lambda k: pieces[k].start_mm):
            p = pieces[k]
            joined = prev is not None and any(lo <= pieces[prev].end_mm and p.start_mm <= hi for lo, hi in spans)
            if not joined:
                counters[(storey, axis)] = counters.get((storey, axis), 0) + 1
            out[k] = f"S{storey}-{axis}{counters[(storey, axis)]}"
            prev = k
    return out


def place_panels(pieces, widths_m, openings=(), half_thickness_mm: int = 0) -> list[PlacedPanel]:
    """Every panel of ``pieces`` at its place (see the module notes), with its layer's name."""
    from lib.solvers.precast.fill import panels_mm
    widths = panels_mm(widths_m)
    order = sorted(range(len(widths)), key=lambda j: -widths[j])
    narrowest = min(widths)
    names = layer_names(list(pieces), openings, half_thickness_mm)
    out = []
    for k, piece in enumerate(pieces):
        pos = piece.start_mm
        for j in order:
            for _ in range(piece.fill.counts[j]):
                out.append(PlacedPanel(piece, names[k], len(out) + 1, pos, pos + widths[j], widths[j], False))
                pos += widths[j]
        if piece.fill.is_cut:
            out.append(PlacedPanel(piece, names[k], len(out) + 1, pos, pos + piece.fill.gap_mm, narrowest, True))
    return out


def casting_of(layout: Layout, casting: Optional[CastingResult] = None) -> CastingResult:
    """The casting to export: the one given, or the layout cast with its walls kept in place.

    A layout exported on its own is cast with ``max_shift_m=0``: the drawing must show the
    walls where the document has them (the wall traverse would move them), while the
    openings still slide along their walls to save cuts (§6 (ii)). For a layout the
    pipeline has just cast this gives back its casting's counts on the example programs;
    the exact result a page shows is exported by passing it as ``casting``.
    """
    if casting is not None:
        return casting
    return cast_layout(layout, max_shift_m=0.0)


def half_thickness_mm(layout: Layout) -> int:
    """Half the wall thickness in whole mm, as the casting rounds it."""
    from lib.solvers.precast.fill import to_mm
    return to_mm(layout.program.wall_thickness_m) // 2


def casting_panels(casting: CastingResult) -> list[PlacedPanel]:
    """Every panel of a casting result (its optimized casting, the one the plant builds),
    grouped by storey and wall layer, along each layer from its start, numbered from 1."""
    from dataclasses import replace
    panels = place_panels(casting.pieces_optimized, casting.layout.program.panels_m, casting.openings_optimized,
                          half_thickness_mm(casting.layout))

    def key(pn: PlacedPanel):
        storey, rest = pn.layer[1:].split("-", 1)
        return int(storey), rest[0], int(rest[1:]), pn.start_mm

    return [replace(pn, index=k + 1) for k, pn in enumerate(sorted(panels, key=key))]

"""The panel schedule of a cast precast layout, as CSV for the precast plant (Liu et al. 2013, §6).

One table with a header and a ``record`` column, so that a spreadsheet can filter it and a
person can read it top to bottom:

- ``panel`` — one row per panel, grouped by wall layer: storey, layer name, the layer's
  axis, face and face line (m), the piece of the layer (a layer is split into pieces by
  openings), the panel's number, its start and end along the layer (m), the stock width
  it is made from and the width as built (m), and ``cut`` (yes/no);
- ``opening`` — one row per door or window: the special panels above (and below, for a
  window) it on both layers (§6 (ii));
- ``total`` — per stock width: full panels, cut panels made from that width, and both;
- ``cuts`` — the number of cut panels, and ``opening panels`` their number.

Panels are placed as :mod:`lib.exchange.panels` says (the DXF draws them at the same
places). The totals are the casting result's: ``CastingResult.panels`` and
``cuts_optimized``.
"""
from __future__ import annotations

import csv
import io
from collections import Counter

from .panels import casting_of, casting_panels, face_name

HEADER = ("record", "storey", "layer", "axis", "face", "face_line_m", "piece", "panel", "start_m", "end_m",
          "stock_width_m", "width_m", "cut", "count")


def _m(mm: int) -> str:
    return f"{mm / 1000:.3f}"


def panel_schedule_csv(layout, casting=None) -> bytes:
    """The panel schedule (see the module notes) as UTF-8 CSV bytes.

    Parameters
    ----------
    layout : Layout
    casting : CastingResult, optional
        Its optimized casting is scheduled; without one, the layout is cast as it stands.
    """
    casting = casting_of(layout, casting)
    panels = casting_panels(casting)
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(HEADER)
    piece_no: dict = {}        # piece -> its number within its layer
    per_layer: Counter = Counter()
    for pn in panels:
        p = pn.piece
        if id(p) not in piece_no:
            per_layer[pn.layer] += 1
            piece_no[id(p)] = per_layer[pn.layer]
        w.writerow(("panel", p.storey, pn.layer, p.axis, face_name(p), _m(p.line_mm), piece_no[id(p)], pn.index,
                    _m(pn.start_mm), _m(pn.end_mm), _m(pn.stock_mm), _m(pn.width_mm), "yes" if pn.is_cut else "no",
                    1))
    for op in casting.openings_optimized:
        special = 2 * (1 if op.kind == "door" else 2)   # above (and below a window), on both layers
        w.writerow(("opening", op.storey, op.kind, op.axis, "", _m(op.line_mm), "", "", _m(op.offset_mm),
                    _m(op.offset_mm + op.width_mm), "", _m(op.width_mm), "", special))
    full = Counter(pn.stock_mm for pn in panels if not pn.is_cut)
    cut = Counter(pn.stock_mm for pn in panels if pn.is_cut)
    from lib.solvers.precast.fill import panels_mm
    for width in sorted(set(panels_mm(casting.layout.program.panels_m)) | set(cut)):
        w.writerow(("total", "", "full panels", "", "", "", "", "", "", "", _m(width), "", "no", full[width]))
        w.writerow(("total", "", "cut panels", "", "", "", "", "", "", "", _m(width), "", "yes", cut[width]))
        w.writerow(("total", "", "stock panels", "", "", "", "", "", "", "", _m(width), "", "", full[width] + cut[width]))
    w.writerow(("cuts", "", "cut panels", "", "", "", "", "", "", "", "", "", "yes", sum(cut.values())))
    w.writerow(("cuts", "", "opening panels", "", "", "", "", "", "", "", "", "", "", casting.special_panels))
    return out.getvalue().encode("utf-8")

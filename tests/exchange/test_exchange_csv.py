"""The panel schedule: its totals are the casting result's, its rows add up to each piece."""
import csv
import io
from collections import Counter, defaultdict

import pytest

from lib.exchange import export
from lib.exchange.schedule import HEADER


def rows(data: bytes):
    return list(csv.DictReader(io.StringIO(data.decode("utf-8"))))


def test_header_and_one_row_per_panel(cast_flat):
    data = export(cast_flat.layout, "csv", casting=cast_flat.casting)
    first = data.decode("utf-8").splitlines()[0]
    assert tuple(first.split(",")) == HEADER
    panels = [r for r in rows(data) if r["record"] == "panel"]
    c = cast_flat.casting
    assert len(panels) == sum(c.panels) + c.cuts_optimized
    assert [int(r["panel"]) for r in panels] == list(range(1, len(panels) + 1))


def test_totals_equal_the_casting_result(cast_flat):
    """Full panels per width = ``CastingResult.panels``; cut panels = ``cuts_optimized``;
    opening panels = ``special_panels``; and the per-panel rows count the same."""
    c = cast_flat.casting
    rs = rows(export(cast_flat.layout, "csv", casting=c))
    widths = [f"{w:.3f}" for w in cast_flat.layout.program.panels_m]
    totals = {(r["layer"], r["stock_width_m"]): int(r["count"]) for r in rs if r["record"] == "total"}
    assert [totals[("full panels", w)] for w in widths] == list(c.panels)
    assert sum(totals[("cut panels", w)] for w in widths) == c.cuts_optimized
    cuts = {r["layer"]: int(r["count"]) for r in rs if r["record"] == "cuts"}
    assert cuts == {"cut panels": c.cuts_optimized, "opening panels": c.special_panels}
    panels = [r for r in rs if r["record"] == "panel"]
    full = Counter(r["stock_width_m"] for r in panels if r["cut"] == "no")
    assert [full[w] for w in widths] == list(c.panels)
    assert sum(r["cut"] == "yes" for r in panels) == c.cuts_optimized
    assert sum(int(r["count"]) for r in rs if r["record"] == "opening") == c.special_panels


def test_panels_fill_each_piece_and_cut_widths_are_the_gaps(cast_flat):
    """Along each piece the panels run end to end from its start to its end; a cut panel is
    narrower than its stock panel (the narrowest) and closes the gap the fill leaves."""
    c = cast_flat.casting
    rs = [r for r in rows(export(cast_flat.layout, "csv", casting=c)) if r["record"] == "panel"]
    by_piece = defaultdict(list)
    for r in rs:
        by_piece[(r["storey"], r["layer"], r["face_line_m"], r["piece"])].append(r)
    assert len(by_piece) == len(c.pieces_optimized)
    ends = sorted((p.storey, p.axis, p.line_mm, p.start_mm, p.end_mm) for p in c.pieces_optimized)
    got = []
    narrowest = f"{min(cast_flat.layout.program.panels_m):.3f}"
    for key, group in by_piece.items():
        start, end = round(float(group[0]["start_m"]) * 1000), round(float(group[-1]["end_m"]) * 1000)
        for a, b in zip(group, group[1:]):
            assert a["end_m"] == b["start_m"]
        for r in group:
            assert float(r["width_m"]) == pytest.approx(float(r["end_m"]) - float(r["start_m"]), abs=1e-9)
            if r["cut"] == "yes":
                assert r["stock_width_m"] == narrowest and float(r["width_m"]) < float(narrowest)
                assert r is group[-1]
            else:
                assert r["width_m"] == r["stock_width_m"]
        got.append((int(key[0]), group[0]["axis"], round(float(key[2]) * 1000), start, end))
    assert sorted(got) == ends


def test_layers_split_by_openings_keep_one_name(cast_flat):
    """A layer cut by a door is one layer in two pieces (§6 (ii)); the schedule names both
    pieces with the layer's name and numbers them 1 and 2."""
    rs = [r for r in rows(export(cast_flat.layout, "csv", casting=cast_flat.casting)) if r["record"] == "panel"]
    pieces = defaultdict(set)
    for r in rs:
        pieces[r["layer"]].add(int(r["piece"]))
    assert any(len(v) >= 2 for v in pieces.values())
    assert all(v == set(range(1, len(v) + 1)) for v in pieces.values())


def test_layout_alone_is_cast_with_its_walls_in_place(cast_flat):
    """Without a casting, the layout is cast where its walls stand: the schedule's panels
    then fill exactly the layout's wall layers (no wall moved: max_shift 0)."""
    from lib.solvers.precast.casting import cast_layout
    rs = rows(export(cast_flat.layout, "csv"))
    c = cast_layout(cast_flat.layout, max_shift_m=0.0)
    assert c.max_shift_m == 0.0
    cuts = {r["layer"]: int(r["count"]) for r in rs if r["record"] == "cuts"}
    assert cuts["cut panels"] == c.cuts_optimized

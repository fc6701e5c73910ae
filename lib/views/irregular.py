"""Pure views of the Irregular tool (Hua 2016): the document, its edits, scenes and hit tests.

The Irregular tab's work is one document, :class:`IrregularDocument`: the room program (with
its ``scale_m_per_px``), the wall components of the vector mode, and the image of the raster
mode (its name and PNG bytes). Everything here is plain data in, plain data out:

- **Edits** return a new document (or program) and a sentence saying what changed: rooms and
  connections, the scale (the image's width in metres, or a known length between two points,
  :func:`scale_from_width`, :func:`scale_from_length`), and the wall components (add, move,
  rotate, change arm lengths, delete).
- **Scenes** (:func:`scene`) in metres, with the origin at the image's bottom-left pixel and
  y up, as the solver's polygons: the detected regions over the image, the rooms of the shown
  result with their names and areas, the template rectangles of the vector result (Fig. 7f),
  the walls, the selected component and the length being measured. :func:`graph_scene` draws
  the connection graph with whole room names.
- **Hit tests** (:func:`hit_component`): the wall of a component the pointer is on (the handle
  the component tool drags), the nearest one; among walls equally near, the smallest component
  (shortest total wall length). :func:`room_at` picks the smallest room or region containing
  a point.
- **The tab's state** (:class:`IrregularState`): the document, what is derived from it (the
  image's pixels and regions, the regions the walls enclose), the latest results, the view
  (:class:`IrregularView`) and the canvas's zoom; the changes of state a person makes
  (:func:`opened`, :func:`with_image_file`, :func:`resegmented`, :func:`with_components`,
  :func:`with_settings`) and the text the tab shows about it (:func:`result_table_html`,
  :func:`legend_html`, :func:`regions_text`). ``lib.widgets.irregular_page`` only wires them
  to widgets.

No widget imports here; ``tests/views/test_views_irregular.py`` exercises this module.
"""
from __future__ import annotations

import base64
import dataclasses
import html
import math
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np
import shapely

from lib.model import Component, ComponentSet, DocumentError, IrregularDocument, Program
from lib.model.components import KINDS
from lib.solvers.irregular import ImageError, decode_image, detect_regions, segment_image
from lib.views.draw import Circle, Poly, Prim, Text, segment
from lib.views.interaction import ViewTransform

FILLS = ("#f4d9a6", "#b9dcb4", "#a9c8ec", "#efb9cf", "#d9d79a", "#a8dcd6", "#e5c0a0", "#c9b8ea", "#f0a8a0",
         "#b0d0a0", "#d0b0d8", "#a0c0c0")
WALL = "#2b2f3a"
SELECTED = "#e07020"
MEASURE = "#d62828"
DEFAULT_LENGTHS = {"bar": (4.0,), "L": (3.0, 3.0), "T": (2.0, 2.0, 3.0), "cross": (2.0, 2.0, 2.0, 2.0),
                   "quad": (3.0, 2.5)}

def image_bytes(doc: IrregularDocument) -> bytes:
    """The document's image as PNG bytes (``b""`` when it has none)."""
    if not doc.image_png_base64:
        return b""
    try:
        return base64.b64decode(doc.image_png_base64, validate=True)
    except (ValueError, TypeError):
        raise DocumentError("image_png_base64", "the image is not valid base64 text") from None


def with_image(doc: IrregularDocument, name: str, png: bytes) -> IrregularDocument:
    return dataclasses.replace(doc, image_name=name, image_png_base64=base64.b64encode(png).decode("ascii"))


# ---- view state ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class IrregularView:
    """``mode`` "raster" or "vector"; ``regions`` / ``method`` steer the segmentation; ``result``
    the index of the raster result shown; ``selected`` the component picked; ``measure`` the
    points (m) clicked for a known length (0, 1 or 2); ``measuring`` whether clicks measure;
    ``graph_pick`` the room picked in the connection graph."""

    mode: str = "raster"
    regions: int = 18
    method: str = "srm"
    result: int = 0
    selected: Optional[str] = None
    measure: tuple = ()
    measuring: bool = False
    graph_pick: Optional[str] = None
    drag_from: Optional[tuple] = field(default=None, compare=False)


MODES = ("raster", "vector")
#: The segmentation methods (``IrregularView.method``), as the tab's messages name them.
METHOD_NAMES = {"srm": "statistical region merging", "graph": "graph segmentation",
                "sketch": "reading the strokes of a hand-drawn plan as walls"}
REGIONS_MIN, REGIONS_MAX = 3, 60
#: Where the canvas looks before there is an image or a wall outline, m.
DEFAULT_BOX_M = (0.0, 0.0, 12.0, 9.0)


# ---- the tab's state ----------------------------------------------------------------------------

@dataclass(frozen=True)
class IrregularState:
    """Everything the Irregular tab shows.

    ``doc`` is the document; ``image`` the decoded RGB of ``doc``'s image; ``seg`` its regions
    at the program's scale; ``units`` the regions' straight-line splits (built by the first
    synthesis); ``regions`` what the components enclose; ``raster`` / ``vector`` the latest
    results (for this document only: an edit of the document drops them); ``view`` the view
    state; ``busy`` what runs; ``message`` the tab's last message as ``(level, text)``;
    ``zoom`` the canvas's view transform as the person left it, ``((box_m, mode), transform)``
    with the box and mode it was set on (while the canvas shows another box or mode it fits
    that one); ``before_drag`` the state when the wall component being dragged was picked up
    (None when nothing is dragged): the whole drag is one undo step back to it.
    """

    doc: IrregularDocument
    view: IrregularView = field(default_factory=IrregularView)
    image: Optional[np.ndarray] = field(default=None, compare=False, repr=False)
    seg: object = field(default=None, compare=False, repr=False)
    units: object = field(default=None, compare=False, repr=False)
    regions: tuple = field(default=(), compare=False, repr=False)
    raster: object = None
    vector: object = None
    busy: str = ""
    message: tuple = ("info", "")
    zoom: Optional[tuple] = None
    before_drag: Optional["IrregularState"] = field(default=None, compare=False, repr=False)

    @property
    def result(self):
        """The latest result of the mode shown (raster or vector), or None."""
        return self.raster if self.view.mode == "raster" else self.vector

    @property
    def image_px(self) -> tuple[int, int]:
        """The image's width and height in pixels, ``(0, 0)`` without one."""
        return (int(self.image.shape[1]), int(self.image.shape[0])) if self.image is not None else (0, 0)

    @property
    def selected_component(self) -> Optional[Component]:
        return component(self.doc.components, self.view.selected) if self.doc.components is not None else None

    @property
    def fitted_to(self) -> tuple:
        """The box (m) and mode the canvas fits: the walls' outline in vector mode, the image
        in raster mode; ``zoom`` applies while they stay."""
        return view_box(self), self.view.mode

    def transform(self, width_px: int, height_px: int) -> ViewTransform:
        """The canvas's view transform: the zoom kept for what is shown, else the fit."""
        key = self.fitted_to
        if self.zoom is not None and self.zoom[0] == key:
            return self.zoom[1]
        return ViewTransform.fit(key[0], width_px, height_px)


def view_box(state: IrregularState) -> tuple[float, float, float, float]:
    """What the canvas fits, in metres: the walls' outline (vector), the image (raster).

    >>> program = Program.from_dict({"schema": 1, "rooms": [{"name": "A", "area_m2": 9}]})
    >>> view_box(IrregularState(IrregularDocument(program)))   # nothing to fit yet
    (0.0, 0.0, 12.0, 9.0)
    >>> walls = IrregularDocument(program, ComponentSet((0, 0, 10, 6), ()))
    >>> view_box(IrregularState(walls, IrregularView(mode="vector")))
    (0.0, 0.0, 10.0, 6.0)
    """
    if state.view.mode == "vector" and state.doc.components is not None:
        return tuple(float(v) for v in state.doc.components.boundary_m)
    if state.seg is not None:
        h, w = state.seg.labels.shape
        return 0.0, 0.0, w * state.seg.scale_m_per_px, h * state.seg.scale_m_per_px
    return DEFAULT_BOX_M


def resegmented(state: IrregularState) -> IrregularState:
    """``state`` with its image's regions found again (for its program's scale and door width,
    and the view's region count and method); its raster result, which was for the old
    regions, is dropped, and so is the length being measured."""
    if state.image is None:
        return replace(state, seg=None, units=None, raster=None)
    seg = segment_image(state.image, regions=int(state.view.regions), program=state.doc.program,
                        method=state.view.method)
    return replace(state, seg=seg, units=None, raster=None, view=replace(state.view, result=0, measure=()))


def with_image_file(state: IrregularState, data: bytes, name: str) -> IrregularState:
    """``state`` with the image file ``data`` (PNG or JPEG) as its image, segmented.

    Raises ValueError with a plain sentence for anything that is not an image it can open
    (a decompression bomb, a truncated file, text), before decoding more than its header.
    """
    from lib.solvers.irregular.synthetic import png_bytes
    try:
        rgb = decode_image(data)   # refuses bombs, truncation and non-images before decoding
    except ImageError as exc:
        raise ValueError(f"{name}: {exc}; the previous image stays") from None
    png = data if data[:8] == b"\x89PNG\r\n\x1a\n" else png_bytes(rgb)   # the document keeps a PNG
    return resegmented(replace(state, doc=with_image(state.doc, name, png), image=rgb))


def with_components(state: IrregularState, cs: ComponentSet) -> IrregularState:
    """``state`` with the wall components ``cs``, the regions they enclose, and no vector result."""
    return replace(state, doc=dataclasses.replace(state.doc, components=cs), regions=detect_regions(cs), vector=None)


def after_document_change(old: IrregularState, new: IrregularState) -> IrregularState:
    """``new``, a change of ``old``'s document, without what belonged to the old document: a raster
    result stays while the program and the image's regions do, a vector result while the program
    and the walls do, the regions' splits while the regions do; whatever ran for the old
    document is dropped (``busy`` cleared)."""
    if new.doc is old.doc:
        return new
    same_program = new.doc.program is old.doc.program
    raster = new.raster if same_program and new.seg is old.seg else None
    vector = new.vector if same_program and new.doc.components is old.doc.components else None
    return replace(new, raster=raster, vector=vector, units=new.units if new.seg is old.seg else None,
                   view=new.view if raster is not None else replace(new.view, result=0), busy="")


def blank_program() -> Program:
    """The program New starts from: a hall with a living room and a bedroom off it."""
    return Program.from_dict({"schema": 1, "rooms": [
        {"name": "Hall", "kind": "hall", "area_m2": 8, "width_m": 2.0, "depth_m": 4.0},
        {"name": "Living", "kind": "living", "area_m2": 18, "width_m": 4.0, "depth_m": 4.5},
        {"name": "Bedroom", "kind": "bedroom", "area_m2": 10, "width_m": 3.0, "depth_m": 3.3}],
        "adjacency": [["Hall", "Living"], ["Hall", "Bedroom"]], "scale_m_per_px": 0.06})


def new_document(doc: IrregularDocument) -> IrregularDocument:
    """New: the blank program and no walls, inside the outline ``doc``'s walls had (if any)."""
    cs = doc.components
    return IrregularDocument(blank_program(), ComponentSet(cs.boundary_m if cs is not None else DEFAULT_BOX_M, ()))


def regions_for(program: Program) -> int:
    """The region count the paper suggests for a program: 2–3 regions a room (2.5 here).

    >>> regions_for(Program.from_dict({"schema": 1, "rooms": [{"name": n, "area_m2": 9} for n in "ABCD"]}))
    10
    """
    return max(REGIONS_MIN, min(REGIONS_MAX, round(2.5 * len(program.rooms))))


def opened(state: IrregularState, doc) -> tuple[IrregularState, str]:
    """The state after Open, Examples, Send or a project's part brought ``doc``, and what to say.

    A room program replaces the program (the image and the walls stay; the region count follows
    the program's size); a component set replaces the walls and shows them; an Irregular
    document replaces everything. Raises ValueError for another kind of document or an image
    it cannot open (nothing changes then).
    """
    s = state
    if isinstance(doc, Program):
        regions = regions_for(doc)
        auto = f"; the region count is now {regions} (2.5 a room)" if regions != s.view.regions else ""
        new = resegmented(replace(s, doc=dataclasses.replace(s.doc, program=doc), view=replace(s.view, regions=regions)))
        return new, (f"Opened the program {doc.name or ''}: {len(doc.rooms)} rooms, {len(doc.adjacency)} "
                     f"connections; the image and walls stay{auto}").replace("  ", " ")
    if isinstance(doc, ComponentSet):
        new = with_components(replace(s, view=replace(s.view, mode="vector", selected=None)), doc)
        return new, f"Opened {len(doc.components)} wall components"
    if isinstance(doc, IrregularDocument):
        new = replace(s, doc=dataclasses.replace(doc, image_name="", image_png_base64=""), image=None, seg=None,
                      units=None, regions=(), raster=None, vector=None)
        data = image_bytes(doc)
        if data:   # segmented for the document's own program
            new = with_image_file(new, data, doc.image_name or "image")
        if doc.components is not None:
            new = with_components(new, doc.components)
        return new, (f"Opened {doc.image_name or 'the document'}: {len(doc.program.rooms)} rooms"
                     + (f", {len(doc.components.components)} wall components" if doc.components else ""))
    raise ValueError(f"the Irregular tab opens room programs, wall components and irregular documents, "
                     f"not {type(doc).__name__} documents")


def drag_to(state: IrregularState, x_m: float, y_m: float, snap) -> IrregularState:
    """The selected component dragged so its grip follows the pointer at (x, y) m, its position
    rounded by ``snap(value_m)``; ``state`` itself when the rounded position does not change."""
    v = state.view
    c = state.selected_component
    if c is None or v.drag_from is None:
        return state
    nx, ny = snap(c.x_m + x_m - v.drag_from[0]), snap(c.y_m + y_m - v.drag_from[1])
    if (nx, ny) == (c.x_m, c.y_m):
        return state
    moved = with_components(state, move_component(state.doc.components, c.id, nx, ny))
    return replace(moved, view=replace(v, drag_from=(v.drag_from[0] + nx - c.x_m, v.drag_from[1] + ny - c.y_m)))


# ---- settings a reload brings back ------------------------------------------------------------------

def settings_of(state: IrregularState) -> dict:
    """What a reload shows again besides the document, as plain JSON data: the mode, the
    segmentation's region count and method, and the canvas's zoom and pan."""
    v = state.view
    out = {"mode": v.mode, "regions": int(v.regions), "method": v.method}
    if state.zoom is not None:
        (box, mode), t = state.zoom
        out["zoom"] = {"box_m": list(box), "mode": mode, "scale_px_per_m": t.scale_px_per_m,
                       "tx_px": t.tx_px, "ty_px": t.ty_px}
    return out


def with_settings(state: IrregularState, settings: dict) -> IrregularState:
    """``state`` with what :func:`settings_of` gave; the settings come back from the browser, so
    each is checked and one that is not right is left as it was. A new region count or method
    segments the image again."""
    v = state.view
    if settings.get("mode") in MODES:
        v = replace(v, mode=settings["mode"])
    regions = settings.get("regions")
    if isinstance(regions, int) and not isinstance(regions, bool) and REGIONS_MIN <= regions <= REGIONS_MAX:
        v = replace(v, regions=regions)
    if settings.get("method") in METHOD_NAMES:
        v = replace(v, method=settings["method"])
    zoom = state.zoom
    z = settings.get("zoom")
    if isinstance(z, dict):
        try:
            box = tuple(float(b) for b in z["box_m"])
            t = ViewTransform(float(z["scale_px_per_m"]), float(z["tx_px"]), float(z["ty_px"]))
            if (len(box) != 4 or z["mode"] not in MODES or not all(map(math.isfinite, (*box, t.tx_px, t.ty_px)))
                    or not 0 < t.scale_px_per_m < math.inf):
                raise ValueError("not a view")
            zoom = ((box, z["mode"]), t)
        except (KeyError, TypeError, ValueError):
            zoom = state.zoom
    new = replace(state, view=replace(v, selected=None if v.mode != state.view.mode else v.selected), zoom=zoom)
    if (v.regions, v.method) != (state.view.regions, state.view.method) and state.image is not None:
        new = resegmented(new)
    return new


# ---- what the tab says ------------------------------------------------------------------------------

RESULT_WORDS = {"topology_unsatisfied": "no layout met every required connection; the best attempt is shown",
                "time_limit": "it stopped at its time limit before any layout met every connection",
                "cancelled": "it was cancelled", "low_quality": "the rooms fit their templates less well than "
                "the target (mean m/A below 0.85)", "no_match": "the walls enclose no arrangement with every "
                "required connection; move or add components and try again"}
M_OVER_A = ("m/A: the share of a room's template rectangle (its wished width × depth, Fig. 7f) that the room "
            "covers; 1 is a perfect fit (Table 4)")
SHAPE_G = "g: how far a room's shape is from its template (eq. 4/5, Table 3); 0 is a perfect fit"


def regions_text(seg) -> str:
    """"5 regions", and what segmentation chose on the way (a sketch read as walls, doors closed).

    >>> from types import SimpleNamespace as S
    >>> regions_text(S(regions=(1, 2), doors=(1,), notes=()))
    '2 regions and 1 door'
    >>> regions_text(S(regions=(), doors=(), notes=("a gap was left open", "the drawing was turned")))
    '0 regions (a gap was left open; the drawing was turned)'
    """
    n = len(seg.regions)
    doors = len(getattr(seg, "doors", ()))
    text = f"{n} region{'s' * (n != 1)}" + (f" and {doors} door{'s' * (doors != 1)}" if doors else "")
    # each note is a clause of its own: joined by a space they ran on ("…widen the program's door
    # the drawing was turned…")
    notes = "; ".join(n.strip().rstrip(".;") for n in getattr(seg, "notes", ()) if n.strip())
    return f"{text} ({notes.rstrip('.')})" if notes else text


def result_message(status: str, what: str) -> tuple[str, str]:
    """The level and sentence for a synthesis that ended with ``status``: ``what`` it made, and
    why it stopped short when it did.

    >>> result_message("time_limit", "0 layout(s) in 20.0 s")
    ('error', '0 layout(s) in 20.0 s: it stopped at its time limit before any layout met every connection')
    """
    if status == "ok":
        return "info", what
    return "error", f"{what}: {RESULT_WORDS.get(status, status.replace('_', ' '))}"


def room_table(rows, columns) -> str:
    """An HTML table of ``rows`` under the headings ``columns`` (every cell escaped)."""
    head = "".join(f"<th style='padding:2px 8px;text-align:left'>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td style='padding:1px 8px'>{html.escape(str(v))}</td>" for v in r) + "</tr>"
                   for r in rows)
    return f"<table style='font:12px sans-serif;border-collapse:collapse'><tr>{head}</tr>{body}</table>"


def shown_layout(state: IrregularState):
    """The raster layout shown (the view's result), or None."""
    r = state.raster
    if state.view.mode != "raster" or r is None or not r.layouts:
        return None
    return r.layouts[min(state.view.result, len(r.layouts) - 1)]


def shown_for_export(state: IrregularState):
    """What Export writes: the raster layout shown, the vector result, or the walls (vector mode)."""
    lay = shown_layout(state)
    if lay is not None:
        return lay
    if state.view.mode == "vector":
        if state.vector is not None and state.vector.rooms:
            return state.vector
        return state.doc.components
    return None


def result_table_html(state: IrregularState) -> str:
    """The table under the canvas: desired against actual areas and each room's shape error g
    of the raster result shown (Tables 1 and 3), or the vector result's template overlap m/A
    (Table 4); "Synthesizing…" while a run goes on, else nothing."""
    lay = shown_layout(state)
    if lay is not None:
        g_rooms, g_sum = shape_errors(lay)   # the caption under the result prints the same G
        rows = [(r.name, f"{r.desired_area_m2:g}", f"{r.area_m2:.1f}", f"{round(100 * r.area_error):+d} %",
                 g, ("whole region" if r.part is None else "split part")
                 + (f", {r.trimmed_m2:.1f} m² left unlabelled" if r.trimmed_m2 > 0.05 else ""))
                for r, g in zip(lay.rooms, g_rooms)]
        rows.append(("Sum", "", "", f"mean |{100 * lay.mean_area_error:.0f} %|", g_sum,
                     f"missing connections: {lay.topology_error}"))
        return (room_table(rows, ["Room", "Desired m² (Table 1)", "Actual m²", "Area error",
                                  "Shape error g (Table 3)", "Region"])
                + f"<div style='font:11px sans-serif;color:#556'>{html.escape(SHAPE_G)}</div>")
    res = state.vector
    if state.view.mode == "vector" and res is not None and res.rooms:
        rows = [(r.name, f"{r.desired_area_m2:g}", f"{r.area_m2:.1f}", f"{r.quality:.2f}", f"{r.cost:.1f}")
                for r in res.rooms]
        rows.append(("Mean", "", "", f"{res.mean_quality:.2f}", f"{res.iterations} moves, {res.seconds:.1f} s"))
        return (room_table(rows, ["Room", "Desired m²", "Actual m²", "Template overlap m/A (Table 4)",
                                  "Cost (eq. 9) m²"])
                + f"<div style='font:11px sans-serif;color:#556'>{html.escape(M_OVER_A)}</div>")
    return "<i style='font:12px sans-serif'>Synthesizing…</i>" if state.busy else ""


def thumbnail_caption(index: int, layout) -> str:
    """The caption under a raster result's thumbnail: its shape error G and mean area error."""
    return (f"<small>Result {index + 1}: shape error G = {shape_errors(layout)[1]} (sum of g over the rooms), "
            f"areas off by {100 * layout.mean_area_error:.0f} % on average</small>")


def thumbnail_scene(layout) -> list[Prim]:
    """A raster result's rooms, filled and named, for its thumbnail."""
    rooms = [r for r in layout.rooms if not r.polygon.is_empty]
    prims: list[Prim] = [Poly(poly_points(r.polygon), fill=FILLS[k % len(FILLS)], stroke=WALL)
                         for k, r in enumerate(layout.rooms) if not r.polygon.is_empty]
    for r in rooms:
        p = r.polygon.representative_point()
        prims.append(Text((p.x, p.y), r.name, size_px=9))
    return prims


def legend_html(state: IrregularState) -> str:
    """The line under the canvas: what is drawn and what the mouse and keys do, in this mode."""
    v = state.view
    if v.mode == "raster":
        return ("<small>Dashed: the regions found in the image. "
                + ("Doors (green leaf and arc): one for each required connection. "
                   if state.raster and state.raster.layouts else "")
                + ("Click the two ends of a known length. " if v.measuring else "")
                + "Wheel: zoom · Esc: cancel · Ctrl+Z: undo</small>")
    return ("<small>Drag a wall component to move it; click to select. Red dashes: the "
            "rooms' template rectangles (Fig. 7f). "
            + ("Doors (green): the required connections. " if state.vector and state.vector.rooms else "")
            + "Wheel: zoom · Delete · Esc · Ctrl+Z</small>")


# ---- program edits --------------------------------------------------------------------------------

def _program_with(program: Program, rooms: list[dict], adjacency) -> Program:
    d = program.to_dict()
    d["rooms"] = rooms
    d["adjacency"] = [list(p) for p in adjacency]
    try:
        return Program.from_dict(d)
    except DocumentError as exc:
        raise ValueError(_plain_document_error(exc)) from None


def _plain_document_error(exc: DocumentError) -> str:
    """A program check's message without its field path (``rooms[3].name: …``)."""
    text = str(exc)
    return text.split(": ", 1)[1] if ": " in text and text.split(": ", 1)[0].startswith(("rooms", "adjacency")) \
        else text


def add_room(program: Program) -> tuple[Program, str]:
    """A new 10 m² room ``Room N`` (no template size)."""
    names = {r.name for r in program.rooms}
    n = len(program.rooms) + 1
    while f"Room {n}" in names:
        n += 1
    rooms = [r.to_dict() for r in program.rooms] + [{"name": f"Room {n}", "kind": "room", "area_m2": 10.0}]
    return _program_with(program, rooms, program.adjacency), f"Added Room {n} (10 m²); connect it in the graph"


def optional_length_text(value_m: Optional[float]) -> str:
    """A template width or depth as its field shows it: ``""`` when not set.

    >>> optional_length_text(None), optional_length_text(3.0), optional_length_text(2.75)
    ('', '3', '2.75')
    """
    return "" if value_m is None else f"{float(value_m):g}"


def _optional_length(name: str, label: str, value) -> Optional[float]:
    """A typed template size: blank (or 0) is "not set"; text that is no number is refused."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    try:
        v = float(str(value).strip().replace(",", ".")) if isinstance(value, str) else float(value)
    except ValueError:
        raise ValueError(f"{name}: expected the {label} in metres (or nothing, for none), got {value!r}") from None
    if not math.isfinite(v) or v < 0 or v > 100:
        raise ValueError(f"{name}: expected the {label} in metres from 0 to 100 (or nothing, for none), "
                         f"got {value!r}")
    return v if v > 0 else None


def edit_room(program: Program, name: str, field_name: str, value) -> tuple[Program, str]:
    """Set ``name``, ``area_m2``, ``width_m`` or ``depth_m`` of a room.

    A template width or depth is optional: ``None``, a blank text or 0 clears it ("not set").
    """
    rooms = [r.to_dict() for r in program.rooms]
    try:
        row = next(r for r in rooms if r["name"] == name)
    except StopIteration:
        raise ValueError(f"there is no room named {name!r}") from None
    adjacency = [list(p) for p in program.adjacency]
    if field_name == "name":
        value = str(value).strip()
        if not value:
            raise ValueError("a room needs a name")
        if value != name and value in {r["name"] for r in rooms}:
            raise ValueError(f"there is already a room named {value!r}")
        row["name"] = value
        row["id"] = value
        adjacency = [[value if n == name else n for n in p] for p in adjacency]
        what = f"Renamed {name} to {value}"
    elif field_name == "area_m2":
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: expected the area in m², got {value!r}") from None
        if not math.isfinite(v) or v <= 0:
            raise ValueError(f"{name}: expected a positive number, got {value!r}")
        row[field_name] = v
        what = f"{name}: area {v:g} m²"
    elif field_name in ("width_m", "depth_m"):
        label = {"width_m": "template width", "depth_m": "template depth"}[field_name]
        v = _optional_length(name, label, value)
        row[field_name] = v
        what = f"{name}: {label} {v:g} m" if v is not None else f"{name}: no {label} (not set)"
    else:
        raise ValueError(f"a room has no field {field_name!r}")
    return _program_with(program, rooms, adjacency), what


def remove_room(program: Program, name: str) -> tuple[Program, str]:
    if len(program.rooms) <= 1:
        raise ValueError("a program needs at least one room")
    rooms = [r.to_dict() for r in program.rooms if r.name != name]
    if len(rooms) == len(program.rooms):
        raise ValueError(f"there is no room named {name!r}")
    adjacency = [p for p in program.adjacency if name not in p]
    return _program_with(program, rooms, adjacency), f"Removed {name}"


def toggle_connection(program: Program, a: str, b: str) -> tuple[Program, str]:
    if a == b:
        raise ValueError("choose two different rooms")
    pairs = [tuple(p) for p in program.adjacency]
    kept = [p for p in pairs if set(p) != {a, b}]
    connect = len(kept) == len(pairs)
    if connect:
        kept.append((a, b))
    return (_program_with(program, [r.to_dict() for r in program.rooms], kept),
            f"{'Connected' if connect else 'Disconnected'} {a} and {b}")


# ---- scale ------------------------------------------------------------------------------------------

def set_scale(program: Program, m_per_px: float) -> tuple[Program, str]:
    """The program with ``scale_m_per_px`` (m per image pixel)."""
    if not (isinstance(m_per_px, (int, float)) and math.isfinite(m_per_px) and m_per_px > 0):
        raise ValueError(f"expected a positive scale in metres per pixel, got {m_per_px!r}")
    d = program.to_dict()
    d["scale_m_per_px"] = float(m_per_px)
    return Program.from_dict(d), f"Scale {m_per_px:.4g} m per pixel"


def scale_from_width(width_px: int, width_m: float) -> float:
    """m per pixel of an image ``width_px`` wide that shows ``width_m`` metres.

    >>> scale_from_width(400, 20.0)
    0.05
    """
    if not width_px > 0:
        raise ValueError("open an image first")
    if not (math.isfinite(width_m) and width_m > 0):
        raise ValueError(f"expected the image's width in metres (above 0), got {width_m!r}")
    return float(width_m) / float(width_px)


def scale_from_length(a_m, b_m, scale_m_per_px: float, length_m: float) -> float:
    """The new m per pixel when the points ``a_m``, ``b_m`` (in metres at the current scale)
    are really ``length_m`` apart.

    >>> scale_from_length((0, 0), (3, 4), 0.05, 10.0)
    0.1
    """
    d_m = math.dist(a_m, b_m)
    if d_m <= 1e-9:
        raise ValueError("the two points are the same; click the two ends of a known length")
    if not (math.isfinite(length_m) and length_m > 0):
        raise ValueError(f"expected the known length in metres (above 0), got {length_m!r}")
    return scale_m_per_px * float(length_m) / d_m


def scale_text(scale_m_per_px: float, width_px: int = 0, height_px: int = 0) -> str:
    """``"0.05 m per pixel; the image is 15.0 × 10.0 m"``."""
    s = f"{scale_m_per_px:.4g} m per pixel"
    if width_px and height_px:
        s += f"; the image is {width_px * scale_m_per_px:.1f} × {height_px * scale_m_per_px:.1f} m"
    return s


# ---- component edits --------------------------------------------------------------------------------

def add_component(cs: ComponentSet, kind: str) -> tuple[ComponentSet, str]:
    """A new component of ``kind`` in the middle of the outline; returns the set and its id."""
    if kind not in KINDS:
        raise ValueError(f"expected a component kind among {', '.join(KINDS)}, got {kind!r}")
    x0, y0, x1, y1 = cs.boundary_m
    ids = {c.id for c in cs.components}
    k = 1
    while f"{kind}{k}" in ids:
        k += 1
    comp = Component(f"{kind}{k}", kind, round((x0 + x1) / 2, 2), round((y0 + y1) / 2, 2), 0.0, DEFAULT_LENGTHS[kind])
    return dataclasses.replace(cs, components=cs.components + (comp,)), comp.id


def component(cs: ComponentSet, cid: Optional[str]) -> Optional[Component]:
    return next((c for c in cs.components if c.id == cid), None)


def move_component(cs: ComponentSet, cid: str, x_m: float, y_m: float) -> ComponentSet:
    c = component(cs, cid)
    if c is None:
        raise ValueError(f"there is no component {cid!r}")
    return cs.with_component(dataclasses.replace(c, x_m=float(x_m), y_m=float(y_m)))


def rotate_component(cs: ComponentSet, cid: Optional[str], degrees: float) -> ComponentSet:
    c = component(cs, cid)
    if c is None:
        raise ValueError("select a component first (click one of its walls)")
    return cs.with_component(dataclasses.replace(c, angle_deg=(c.angle_deg + degrees) % 360.0))


def set_lengths(cs: ComponentSet, cid: Optional[str], text: str) -> ComponentSet:
    c = component(cs, cid)
    if c is None:
        raise ValueError("select a component first (click one of its walls)")
    try:
        values = tuple(float(v) for v in str(text).replace(";", ",").split(","))
    except ValueError:
        raise ValueError(f"expected arm lengths in metres separated by commas, got {text!r}") from None
    if len(values) != KINDS[c.kind] or not all(0 < v < 100 and math.isfinite(v) for v in values):
        raise ValueError(f"a {c.kind} needs {KINDS[c.kind]} positive lengths under 100 m")
    return cs.with_component(dataclasses.replace(c, lengths_m=values))


def delete_component(cs: ComponentSet, cid: Optional[str]) -> ComponentSet:
    c = component(cs, cid)
    if c is None:
        raise ValueError("select a component first (click one of its walls)")
    return dataclasses.replace(cs, components=tuple(x for x in cs.components if x.id != c.id))


# ---- hit tests ---------------------------------------------------------------------------------------

def _distance_to_segment(x, y, a, b) -> float:
    (ax, ay), (bx, by) = a, b
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / L2))
    return math.hypot(ax + t * dx - x, ay + t * dy - y)


def hit_component(cs: ComponentSet, x: float, y: float, tol_m: float) -> Optional[str]:
    """Id of the component whose wall passes within ``tol_m`` of (x, y): the nearest; among
    walls equally near (within 1 mm), the smallest component (shortest total wall length)."""
    best, key = None, None
    for c in cs.components:
        d = min((_distance_to_segment(x, y, a, b) for a, b in c.segments()), default=math.inf)
        if d <= tol_m:
            k = (round(d, 3), sum(math.dist(a, b) for a, b in c.segments()))
            if key is None or k < key:
                best, key = c.id, k
    return best


def room_at(polygons, x: float, y: float) -> Optional[int]:
    """Index of the smallest polygon containing (x, y), or ``None``."""
    p = shapely.Point(x, y)
    best, area = None, math.inf
    for i, poly in enumerate(polygons):
        if poly is not None and not poly.is_empty and poly.covers(p) and poly.area < area:
            best, area = i, poly.area
    return best


# ---- numbers shown ----------------------------------------------------------------------------------

def shape_errors(layout) -> tuple[tuple[str, ...], str]:
    """Each room's shape error g as shown (two decimals) and their sum G, as shown.

    The table's column and the result's caption both print these strings, so the numbers on
    screen add up: each g is rounded to hundredths once, and G is the sum of those rounded
    hundredths (exact integer arithmetic), not the rounded sum of the unrounded values (which
    differs from what the column adds up to by up to 0.005 per room). G is the sum of the
    rooms' shape costs (eq. 5 or eq. 4, Table 3's "Err sum"); the area term the annealing adds
    is left out, as the column leaves it out.

    Parameters
    ----------
    layout : RasterLayout
        Its rooms' ``shape_cost``.

    Returns
    -------
    (per_room, total)
        ``per_room[k]`` for ``layout.rooms[k]``, and ``total``.

    Examples
    --------
    Three rooms of g = 0.334 each show 0.33 three times, and G = 0.99 (not 1.00):

    >>> from types import SimpleNamespace as R
    >>> shape_errors(R(rooms=[R(shape_cost=0.334)] * 3))
    (('0.33', '0.33', '0.33'), '0.99')
    """
    hundredths = [int(round(100 * float(r.shape_cost))) for r in layout.rooms]
    return tuple(f"{h / 100:.2f}" for h in hundredths), f"{sum(hundredths) / 100:.2f}"


# ---- doors ----------------------------------------------------------------------------------------

DOOR = "#1d7a3a"


@dataclass(frozen=True)
class DoorMark:
    """A door drawn on the result: between rooms ``a`` and ``b``, its two ends (m), and whether
    it is a door drawn in the sketch (True) or one placed in the middle of the shared wall."""

    a: str
    b: str
    ends_m: tuple
    drawn: bool = False


def door_marks(document: IrregularDocument, view: IrregularView, result, seg=None) -> list[DoorMark]:
    """The doors of the required connections of the shown result.

    A connection that a sketch's drawn door joins gets that door where it is drawn (its gap,
    closed for segmentation, :class:`.linework.Door`); any other connection whose rooms share an
    edge gets a door ``Program.door_m[0]`` wide in the middle of the longest stretch of that
    edge (:func:`lib.solvers.irregular.topology.door_segment`). A missing connection gets none:
    the table names it.
    """
    from lib.solvers.irregular.topology import DEFAULT_MAX_GAP_M, door_segment
    rooms = shown_rooms(view, result if view.mode == "raster" else None, result if view.mode == "vector" else None)
    if not rooms:
        return []
    program = document.program
    door_m = program.door_m[0]
    poly = {name: p for name, p, _ in rooms}
    region = {}
    scale = program.scale_m_per_px
    if view.mode == "raster":
        lay = result.layouts[min(view.result, len(result.layouts) - 1)]
        region = {r.name: r.region for r in lay.rooms}
        scale = seg.scale_m_per_px if seg is not None else scale
    drawn = tuple(getattr(seg, "doors", ())) if view.mode == "raster" else ()
    out = []
    for a, b in program.adjacency:
        pa, pb = poly.get(a), poly.get(b)
        if pa is None or pb is None or pa.is_empty or pb.is_empty:
            continue
        mark = None
        for d in drawn:
            if {region.get(a), region.get(b)} == set(d.regions) and \
                    all(shapely.Point(d.centre_m).distance(p) <= DEFAULT_MAX_GAP_M for p in (pa, pb)):
                mark = DoorMark(a, b, (tuple(d.start_m), tuple(d.end_m)), True)
                break
        if mark is None:
            ends = door_segment(pa, pb, door_m, DEFAULT_MAX_GAP_M, 2.0 * scale)
            if ends is not None:
                mark = DoorMark(a, b, ends)
        if mark is not None:
            out.append(mark)
    return out


def door_prims(marks, rooms: dict) -> list[Prim]:
    """A door as a plan shows one: the wall opened (paper-white), a jamb at each end, and the
    leaf swung a quarter turn into the first room with its arc."""
    prims: list[Prim] = []
    for m in marks:
        (ax, ay), (bx, by) = m.ends_m
        L = math.hypot(bx - ax, by - ay)
        if L <= 1e-9:
            continue
        ux, uy = (bx - ax) / L, (by - ay) / L
        nx, ny = -uy, ux
        mid = shapely.Point(0.5 * (ax + bx) + 0.05 * nx, 0.5 * (ay + by) + 0.05 * ny)
        room = rooms.get(m.a)
        if room is not None and not room.is_empty and room.distance(mid) > room.distance(
                shapely.Point(0.5 * (ax + bx) - 0.05 * nx, 0.5 * (ay + by) - 0.05 * ny)):
            nx, ny = -nx, -ny                       # swing into the first room
        prims.append(segment((ax, ay), (bx, by), "#ffffff", 7))
        j = 0.18                                    # jambs: 0.18 m to each side of the wall's centre
        prims.append(segment((ax - j * nx, ay - j * ny), (ax + j * nx, ay + j * ny), WALL, 2.5))
        prims.append(segment((bx - j * nx, by - j * ny), (bx + j * nx, by + j * ny), WALL, 2.5))
        prims.append(segment((ax, ay), (ax + L * nx, ay + L * ny), DOOR, 2))
        arc = tuple((ax + L * (math.cos(t) * nx + math.sin(t) * ux), ay + L * (math.cos(t) * ny + math.sin(t) * uy))
                    for t in [k * math.pi / 24 for k in range(13)])
        prims.append(Poly(arc, stroke=DOOR, width_px=1.2, closed=False, dash=True))
    return prims


# ---- scenes ------------------------------------------------------------------------------------------

def poly_points(poly) -> tuple:
    if poly is None or poly.is_empty:
        return ()
    if poly.geom_type == "MultiPolygon":
        poly = max(poly.geoms, key=lambda g: g.area)
    return tuple((float(x), float(y)) for x, y in poly.exterior.coords[:-1])


def shown_rooms(view: IrregularView, raster_result=None, vector_result=None) -> list:
    """``(name, polygon, label)`` of the rooms of the result shown in ``view.mode``."""
    if view.mode == "raster" and raster_result is not None and raster_result.layouts:
        lay = raster_result.layouts[min(view.result, len(raster_result.layouts) - 1)]
        return [(r.name, r.polygon, f"{r.name} {r.area_m2:.1f} m²") for r in lay.rooms]
    if view.mode == "vector" and vector_result is not None and vector_result.rooms:
        return [(r.name, r.polygon, f"{r.name} {r.area_m2:.1f} m²") for r in vector_result.rooms]
    return []


def scene(document: IrregularDocument, result, view: IrregularView, seg=None, regions=()) -> list[Prim]:
    """What the Irregular canvas shows, in metres (the image behind it is drawn by the page).

    Parameters
    ----------
    document : IrregularDocument
    result : RasterResult or VectorResult or None
        The latest result of the view's mode.
    view : IrregularView
    seg : SegmentResult, optional
        The image's regions (raster mode).
    regions : tuple of Polygon
        The regions the components enclose (vector mode, before synthesis).
    """
    prims: list[Prim] = []
    raster = result if view.mode == "raster" else None
    vector = result if view.mode == "vector" else None
    if view.mode == "raster" and seg is not None:
        for reg in seg.regions:
            pts = poly_points(reg.polygon)
            if pts:
                prims.append(Poly(pts, stroke="#ffffff", width_px=1.5))
                prims.append(Poly(pts, stroke="#303040", width_px=0.8, dash=True))
    cs = document.components
    if view.mode == "vector" and cs is not None:
        x0, y0, x1, y1 = cs.boundary_m
        prims.append(Poly(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), fill="#ffffff"))
        if not (vector and vector.rooms):
            for reg in regions:
                pts = poly_points(reg)
                if pts:
                    prims.append(Poly(pts, fill="#eef2f8", stroke="#c8d0e0", width_px=1))
    rooms = shown_rooms(view, raster, vector)
    # over a sketch the rooms are opaque: the drawing's own labels and strokes inside a room would
    # show through under the room's label (its walls stay in view between the rooms)
    alpha = 1.0 if getattr(seg, "method", "") == "sketch" else 0.85
    for k, (name, poly, label) in enumerate(rooms):
        pts = poly_points(poly)
        if pts:
            prims.append(Poly(pts, fill=FILLS[k % len(FILLS)], stroke=WALL, width_px=1.5, alpha=alpha))
    if view.mode == "vector" and cs is not None:
        if vector and vector.rooms:
            for r in vector.rooms:
                prims.append(Poly(poly_points(r.template), stroke="#b03030", width_px=1.2, dash=True))
            walls = vector.components
        else:
            walls = cs
        x0, y0, x1, y1 = walls.boundary_m
        prims.append(Poly(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), stroke=WALL, width_px=3))
        outline = shapely.box(x0, y0, x1, y1)
        for c in walls.components:
            for a, b in c.segments():
                # walls end at the outline, as in detect_regions; the part outside is faint
                prims.append(segment(a, b, "#c0c6d2", 1.5))
                for part in shapely.get_parts(shapely.LineString([a, b]).intersection(outline)):
                    if part.geom_type == "LineString" and part.length > 0:
                        prims.append(Poly(tuple(part.coords), stroke=WALL, width_px=3, closed=False))
        c = component(cs, view.selected)
        if c is not None and not (vector and vector.rooms):
            prims += [segment(a, b, SELECTED, 5) for a, b in c.segments()]
    if rooms:
        prims += door_prims(door_marks(document, view, result, seg), {name: poly for name, poly, _ in rooms})
    for name, poly, label in rooms:
        if poly is not None and not poly.is_empty:
            p = poly.representative_point()
            prims.append(Text((p.x, p.y), label, size_px=11))
    if view.mode == "raster" and view.measure:
        pts = view.measure
        for q in pts:
            prims.append(Circle(tuple(q), 4, fill=MEASURE))
        if len(pts) == 2:
            prims.append(segment(tuple(pts[0]), tuple(pts[1]), MEASURE, 2, dash=True))
            mid = ((pts[0][0] + pts[1][0]) / 2, (pts[0][1] + pts[1][1]) / 2)
            prims.append(Text(mid, f"{math.dist(pts[0], pts[1]):.2f} m at this scale", color=MEASURE, size_px=12))
    return prims


GRAPH_W, GRAPH_H = 380, 230


def graph_positions(program: Program, width_px: int = GRAPH_W, height_px: int = GRAPH_H) -> dict:
    """Node positions (px) of the connection graph: rooms on an ellipse, in program order."""
    names = [r.name for r in program.rooms]
    n = max(len(names), 1)
    cx, cy = width_px / 2, height_px / 2
    rx, ry = width_px / 2 - 60, height_px / 2 - 28
    return {nm: (cx + rx * math.cos(2 * math.pi * k / n - math.pi / 2),
                 cy + ry * math.sin(2 * math.pi * k / n - math.pi / 2)) for k, nm in enumerate(names)}


def graph_hit(pos: dict, x_px: float, y_px: float, tol_px: float = 16.0) -> Optional[str]:
    best, d0 = None, tol_px
    for n, (px, py) in pos.items():
        d = math.hypot(px - x_px, py - y_px)
        if d <= d0:
            best, d0 = n, d
    return best


def graph_scene(program: Program, pos: dict, pick: Optional[str] = None) -> list[Prim]:
    """The connection graph in pixels (use an identity transform): links, a disc per room,
    and each room's whole name beside its disc (never cut to a few letters)."""
    out: list[Prim] = [segment(pos[a], pos[b], "#7a8499", 1.5) for a, b in program.adjacency]
    for k, r in enumerate(program.rooms):
        out.append(Circle(pos[r.name], 9, fill=FILLS[k % len(FILLS)], stroke=WALL, width_px=1))
        if r.name == pick:
            out.append(Circle(pos[r.name], 13, stroke="#1d4ed8", width_px=3))
    for r in program.rooms:
        x, y = pos[r.name]
        out.append(Text((x, y + 17), r.name, color="#1b1f24", size_px=11))
    return out


class PixelTransform:
    """Identity ``to_screen`` for scenes already in pixels (the graph)."""

    scale_px_per_m = 1.0

    @staticmethod
    def to_screen(x, y):
        return x, y

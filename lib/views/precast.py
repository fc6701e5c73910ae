"""Pure views of the Precast tool (Liu et al. 2013): program edits, scenes, hit tests.

Everything the Precast tab shows is a list of drawing primitives made here from the
documents (the ``Program`` and its placed ``Layout``), the latest solver result and the view
state, and drawn by the one backend :mod:`lib.views.draw` on the canvas, in SVG and in PNG.

- **Edits** take a program and return a new, validated program (through its JSON reader,
  so every document check runs) and a sentence saying what changed.
- **Scenes**: :func:`scene` for the layout canvas in its four views — Layout (rooms and
  walls), Casting (the panels on each wall face, cut panels red; §6, Fig. 8), 3D (the
  storey's walls and panels in an isometric view) and Steps (the stages of the
  regeneration, Fig. 4) — and :func:`graph_scene` for the connection graph.
- **Hit tests** with a stated priority (:func:`hit`): first the handle the active tool
  edits (an inner wall, for the drag that moves it, §5.1 (i)), then the smallest room
  under the pointer (the room a click selects or swaps, §5.1 (ii)).

No widget imports here; ``tests/views/test_views_precast.py`` exercises this module.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np

from lib.model import Program, ProgramRoom, Weights
from lib.solvers.precast import CastingResult, Layout, LayoutResult, WallSegment, wall_segments
from lib.solvers.precast.pipeline import nearest_inner_wall
from lib.views.draw import Poly, Prim, Text, rect_poly, segment
from lib.views.interaction import ViewTransform

MODES = ("Layout", "Casting", "3D", "Steps")
KIND_COLOURS = {
    "living": "#f6d8a8", "dining": "#f3c98b", "kitchen": "#f0b87a", "bedroom": "#b9d3ee", "study": "#c8e0c0",
    "office": "#c8e0c0", "meeting": "#d9cfe9", "bath": "#a9dedb", "toilet": "#a9dedb", "laundry": "#c3e4e2",
    "storage": "#d8d8d8", "hall": "#ece6da", "entry": "#e4dccb", "porch": "#e4dccb", "stair": "#b0a89c",
    "balcony": "#dfeccd", "room": "#e6e0f0",
}
PANEL = "#5b6b7f"
PANEL_CUT = "#d62828"
WALL = "#2b2f36"
WALL_FAINT = "#9aa3ad"
SELECTED = "#1d4ed8"
DRAGGED = "#e76f51"
STEP_BEFORE = "before the optimization"


def room_colour(kind: str) -> str:
    return KIND_COLOURS.get(kind, "#e6e0f0")


# ---- view state ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class PrecastView:
    """What the Precast canvas shows, apart from the documents.

    ``mode`` one of :data:`MODES`; ``step`` the regeneration stage shown in Steps (0 is the
    layout before the optimization; ``None`` the last); ``casting`` ``"Optimized"`` or
    ``"Direct"``; ``selected`` the room picked for a swap; ``drag`` the inner wall being
    dragged and its offset (m); ``graph_pick`` the room picked in the connection graph;
    ``graph_pos`` node positions of the graph, ``((name, (x, y)), ...)`` in graph units.
    """

    storey: int = 0
    mode: str = "Layout"
    step: Optional[int] = None
    casting: str = "Optimized"
    selected: Optional[str] = None
    drag: Optional[tuple[WallSegment, float]] = None
    graph_pick: Optional[str] = None
    graph_pos: tuple = field(default=())


# ---- program edits ------------------------------------------------------------------------------

def validated(program: Program) -> Program:
    """The program read back through its JSON reader: every document check runs."""
    return Program.from_dict(program.to_dict())


def edit_room(program: Program, index: int, field_name: str, value) -> tuple[Program, str]:
    """Set one field (``name``, ``kind``, ``area_m2``, ``storey``) of room ``index``.

    A new name is carried into the connections. Raises ``ValueError`` in plain words.
    """
    rooms = list(program.rooms)
    if not 0 <= index < len(rooms):
        raise ValueError(f"there is no room number {index + 1}")
    old = rooms[index]
    adjacency = program.adjacency
    if field_name == "name":
        value = str(value).strip()
        if not value:
            raise ValueError("a room needs a name")
        if value in {r.name for r in rooms if r is not old}:
            raise ValueError(f"there is already a room named {value!r}")
        adjacency = tuple(tuple(value if n == old.name else n for n in pair) for pair in adjacency)
        rooms[index] = replace(old, name=value, id=value)
        what = f"Renamed {old.name} to {value}"
    elif field_name == "area_m2":
        value = float(value)
        if not (value > 0 and math.isfinite(value)):
            raise ValueError(f"{old.name}: expected an area above 0 m², got {value:g}")
        rooms[index] = replace(old, area_m2=value)
        what = f"{old.name}: target area {old.area_m2:g} → {value:g} m²"
    elif field_name == "storey":
        value = int(value)
        if not 0 <= value < program.storeys:
            raise ValueError(f"{old.name}: storey {value} does not exist (storeys 0 to {program.storeys - 1})")
        rooms[index] = replace(old, storey=value)
        what = f"{old.name} moved to storey {value}"
    elif field_name == "kind":
        rooms[index] = replace(old, kind=str(value))
        what = f"{old.name} is now a {value}"
    else:
        raise ValueError(f"a room has no field {field_name!r}")
    return validated(replace(program, rooms=tuple(rooms), adjacency=adjacency)), what


def add_room(program: Program, storey: int = 0) -> tuple[Program, str]:
    """A new 9 m² room ``roomN`` on ``storey``."""
    names = {r.name for r in program.rooms}
    n = 1
    while f"room{n}" in names:
        n += 1
    room = ProgramRoom(f"room{n}", 9.0, "room", min(max(storey, 0), program.storeys - 1))
    return validated(replace(program, rooms=program.rooms + (room,))), f"Added {room.name} (9 m²); connect it in the graph"


def remove_room(program: Program, name: str) -> tuple[Program, str]:
    """The program without room ``name`` and its connections."""
    if len(program.rooms) <= 1:
        raise ValueError("a program needs at least one room")
    if name not in {r.name for r in program.rooms}:
        raise ValueError(f"there is no room named {name!r}")
    rooms = tuple(r for r in program.rooms if r.name != name)
    adjacency = tuple(p for p in program.adjacency if name not in p)
    gone = len(program.adjacency) - len(adjacency)
    return (validated(replace(program, rooms=rooms, adjacency=adjacency)),
            f"Removed {name}" + (f" and its {gone} connection{'s' * (gone != 1)}" if gone else ""))


def toggle_connection(program: Program, a: str, b: str) -> tuple[Program, str]:
    """Add the connection a–b, or remove it if present."""
    if a == b:
        raise ValueError("a room cannot connect to itself")
    pairs = list(program.adjacency)
    kept = [p for p in pairs if set(p) != {a, b}]
    if len(kept) == len(pairs):
        kept.append((a, b))
        msg = f"Connected {a} and {b}"
    else:
        msg = f"Disconnected {a} and {b}"
    return validated(replace(program, adjacency=tuple(kept))), msg


def parse_panels(text: str) -> tuple[float, ...]:
    """Panel widths (m) from ``"0.6, 0.9, 1.2"``."""
    try:
        panels = tuple(float(v) for v in str(text).replace(";", ",").split(",") if v.strip())
    except ValueError:
        raise ValueError(f"expected panel widths in metres separated by commas, got {text!r}") from None
    if not panels:
        raise ValueError("expected at least one panel width in metres")
    return panels


def edit_settings(program: Program, outline_m=None, storeys=None, panels_m=None, wall_thickness_m=None,
                  weights: Optional[dict] = None) -> tuple[Program, str]:
    """Change the outline (m), storey count, panel widths (m), wall thickness (m) or the weights λ.

    Rooms on storeys that no longer exist move to the top storey, and the message says so.
    """
    changes = {}
    notes = []
    if outline_m is not None:
        changes["outline_m"] = (float(outline_m[0]), float(outline_m[1]))
        notes.append(f"outline {changes['outline_m'][0]:g} × {changes['outline_m'][1]:g} m")
    if storeys is not None:
        storeys = int(storeys)
        changes["storeys"] = storeys
        moved = [r.name for r in program.rooms if r.storey >= storeys]
        if moved:
            changes["rooms"] = tuple(replace(r, storey=min(r.storey, storeys - 1)) for r in program.rooms)
            notes.append(f"{storeys} storeys ({', '.join(moved)} moved to storey {storeys - 1})")
        else:
            notes.append(f"{storeys} storeys")
    if panels_m is not None:
        changes["panels_m"] = tuple(panels_m)
        notes.append("panels " + ", ".join(f"{w:g}" for w in panels_m) + " m")
    if wall_thickness_m is not None:
        changes["wall_thickness_m"] = float(wall_thickness_m)
        notes.append(f"walls {float(wall_thickness_m):g} m thick")
    if weights is not None:
        w = {k: getattr(program.weights, k) for k in ("area", "aspect", "boundary", "precast")}
        w.update({k: float(v) for k, v in weights.items()})
        changes["weights"] = Weights(**w)
        notes.append("weights " + ", ".join(f"λ {k} {v:g}" for k, v in weights.items()))
    return validated(replace(program, **changes)), "Program: " + "; ".join(notes)


def area_offsets(program: Program, layout: Layout) -> dict[str, tuple[float, float]]:
    """Each placed room's area against the program's target now, scaled to the layout's outline.

    Returns ``{name: (scaled_target_m2, relative_error)}`` for the rooms of ``program`` that the
    layout places. The targets are the program's, not the ones the layout was made for: after a
    room's target is edited, its "in plan" figure speaks of the new target before Generate
    (the layout's own errors would still compare with the old one). Each storey's targets are
    shared out over the layout's outline as :func:`lib.solvers.precast.layout.scaled_targets_m2`
    does.

    Examples
    --------
    >>> from lib.model import PlacedRoom
    >>> p = Program(rooms=(ProgramRoom("a", 30.0), ProgramRoom("b", 10.0)), outline_m=(10.0, 5.0))
    >>> lay = Layout(p, (10.0, 5.0), (PlacedRoom("a", "room", 0, ((0, 0, 7, 5),), 30.0),
    ...                                PlacedRoom("b", "room", 0, ((7, 0, 10, 5),), 10.0)))
    >>> {k: (round(t, 2), round(e, 3)) for k, (t, e) in area_offsets(p, lay).items()}
    {'a': (37.5, -0.067), 'b': (12.5, 0.2)}
    >>> p2 = edit_room(p, 0, "area_m2", 40.0)[0]
    >>> {k: (round(t, 2), round(e, 3)) for k, (t, e) in area_offsets(p2, lay).items()}
    {'a': (40.0, -0.125), 'b': (10.0, 0.5)}
    """
    W, H = layout.outline_m
    placed = {}
    for r in program.rooms:
        try:
            placed[r.name] = layout.room(r.name).area_m2
        except KeyError:
            continue
    out: dict[str, tuple[float, float]] = {}
    for storey in sorted({r.storey for r in program.rooms}):
        rooms = [r for r in program.rooms if r.storey == storey and r.name in placed]
        total = sum(r.area_m2 for r in program.rooms if r.storey == storey)
        if total <= 0:
            continue
        for r in rooms:
            scaled = r.area_m2 * W * H / total
            out[r.name] = (scaled, (placed[r.name] - scaled) / scaled)
    return out


def program_following_layout(program: Program, layout: Layout) -> tuple[Program, list[str]]:
    """The program whose target areas are the layout's (a wall drag moves area between rooms).

    Returns the program and one phrase per changed room (``"living 20 → 22 m²"``), so the
    room list, the plan and a later Generate agree on what each room should measure.
    """
    targets = {r.name: r.target_m2 for r in layout.rooms}
    rooms, notes = [], []
    for r in program.rooms:
        t = targets.get(r.name)
        if t is not None and abs(t - r.area_m2) > 1e-6:
            t = round(t, 2)
            notes.append(f"{r.name} {r.area_m2:g} → {t:g} m²")
            r = replace(r, area_m2=t)
        rooms.append(r)
    if not notes:
        return program, []
    return validated(replace(program, rooms=tuple(rooms))), notes


# ---- geometry helpers (moved here from the page: pure) ------------------------------------------

def panel_strips(casting: CastingResult, storey: int, optimized: bool = True, depth_m: float = 0.06):
    """Rectangles (x0, y0, x1, y1, is_cut) of every panel on the storey's face layers (m).

    Each piece is drawn as its panels laid from its start, widest first, then the cut panel
    filling the leftover; the strip sits on the face line, ``depth_m`` thick towards the wall's
    centre.
    """
    pieces = casting.pieces_optimized if optimized else casting.pieces_direct
    widths = [w * 1000 for w in casting.layout.program.panels_m]
    out = []
    for p in pieces:
        if p.storey != storey:
            continue
        cur = p.start_mm
        seq = sorted((widths[j] for j, n in enumerate(p.fill.counts) for _ in range(n)), reverse=True)
        spans = []
        for w in seq:
            spans.append((cur, cur + w, False))
            cur += w
        if p.end_mm > cur:
            spans.append((cur, p.end_mm, True))
        c = p.line_mm / 1000
        a, b = sorted((c, c - p.face * depth_m))
        for s0, s1, cut in spans:
            if p.axis == "x":
                out.append((s0 / 1000, a, s1 / 1000, b, cut))
            else:
                out.append((a, s0 / 1000, b, s1 / 1000, cut))
    return out


def isometric(x: float, y: float, z: float, angle_deg: float = 30.0) -> tuple[float, float]:
    """Isometric projection to a 2D world point (m): x to the lower right, y to the upper right."""
    a = math.radians(angle_deg)
    return (x - y) * math.cos(a), (x + y) * math.sin(a) + z


def iso_walls(layout: Layout, storey: int, height_m: float = 2.8, casting: Optional[CastingResult] = None):
    """The storey's walls as boxes in painter's order, with the panels on their visible faces.

    Returns ``(floor, boxes)``: ``floor`` is the projected outline polygon; each box is a
    dict with ``faces`` (three projected polygons: south face, west face, top — the faces
    a viewer from the south-west sees), ``colours``, and ``panels``: projected quads of
    the panels on its visible faces with ``cut`` flags. Boxes are sorted far to near.
    """
    t = layout.program.wall_thickness_m
    W, H = layout.outline_m
    boxes = []
    for w in wall_segments(layout, storey):
        if w.is_horizontal:
            a0, a1, c = min(w.x0, w.x1), max(w.x0, w.x1), w.y0
            box = (a0 - t / 2, c - t / 2, a1 + t / 2, c + t / 2)
        else:
            a0, a1, c = min(w.y0, w.y1), max(w.y0, w.y1), w.x0
            box = (c - t / 2, a0 - t / 2, c + t / 2, a1 + t / 2)
        boxes.append({"axis": "x" if w.is_horizontal else "y", "c": c, "a0": a0, "a1": a1, "box": box,
                      "panels": []})
    if casting is not None:
        widths = [w * 1000 for w in casting.layout.program.panels_m]
        for p in casting.pieces_optimized:
            if p.storey != storey or p.face != -1:
                continue   # only south and west faces face the viewer
            centre = (p.line_mm / 1000) + t / 2
            seq = sorted((widths[j] for j, n in enumerate(p.fill.counts) for _ in range(n)), reverse=True)
            spans, cur = [], p.start_mm
            for wd in seq:
                spans.append((cur, cur + wd, False))
                cur += wd
            if p.end_mm > cur:
                spans.append((cur, p.end_mm, True))
            for b in boxes:
                if b["axis"] == p.axis and abs(b["c"] - centre) < 1e-6 and \
                        b["a0"] - t <= p.start_mm / 1000 <= b["a1"] + t:
                    for s0, s1, cut in spans:
                        s0, s1 = s0 / 1000, s1 / 1000
                        f = p.line_mm / 1000
                        pts = ([(s0, f, 0), (s1, f, 0), (s1, f, height_m), (s0, f, height_m)] if p.axis == "x"
                               else [(f, s0, 0), (f, s1, 0), (f, s1, height_m), (f, s0, height_m)])
                        b["panels"].append((np.array([isometric(*q) for q in pts]), cut))
                    break
    boxes.sort(key=lambda b: -(b["box"][0] + b["box"][1] + b["box"][2] + b["box"][3]))
    out = []
    for b in boxes:
        x0, y0, x1, y1 = b["box"]
        h = height_m
        south = [(x0, y0, 0), (x1, y0, 0), (x1, y0, h), (x0, y0, h)]
        west = [(x0, y0, 0), (x0, y1, 0), (x0, y1, h), (x0, y0, h)]
        top = [(x0, y0, h), (x1, y0, h), (x1, y1, h), (x0, y1, h)]
        out.append({"faces": [np.array([isometric(*q) for q in f]) for f in (south, west, top)],
                    "colours": ["#c9c4bb", "#b3ada3", "#ece8e0"], "panels": b["panels"]})
    floor = np.array([isometric(*q) for q in [(0, 0, 0), (W, 0, 0), (W, H, 0), (0, H, 0)]])
    return floor, out


# ---- what is shown ------------------------------------------------------------------------------

def shown_layout(result: Optional[LayoutResult], view: PrecastView,
                 pending: Optional[Layout] = None) -> tuple[Optional[Layout], str]:
    """The layout the canvas shows and a caption: the pending (moved, not yet optimized)
    layout if there is one, the direct casting's layout, a regeneration stage, or the result."""
    if pending is not None:
        return pending, "moved; optimizing…"
    if result is None:
        return None, ""
    if view.mode == "Casting" and view.casting == "Direct":
        return (result.regeneration.layout if result.regeneration is not None else result.start), "direct casting"
    if view.mode == "Steps" and result.regeneration is not None:
        steps = result.regeneration.steps
        k = len(steps) if view.step is None else min(max(view.step, 0), len(steps))
        if k == 0:
            return result.start, STEP_BEFORE
        return steps[k - 1].layout, steps[k - 1].label
    return result.layout, ""


def step_count(result: Optional[LayoutResult]) -> int:
    return len(result.regeneration.steps) if result is not None and result.regeneration is not None else 0


def view_box(layout: Optional[Layout], view: PrecastView, margin_m: float = 0.5):
    """The world box (m) the canvas fits: the outline, or the 3D view's extent."""
    if layout is None:
        return (0.0, 0.0, 10.0, 8.0)
    if view.mode == "3D":
        floor, boxes = iso_walls(layout, view.storey)
        pts = np.vstack([floor] + [f for b in boxes for f in b["faces"]])
        return (float(pts[:, 0].min()) - margin_m, float(pts[:, 1].min()) - margin_m,
                float(pts[:, 0].max()) + margin_m, float(pts[:, 1].max()) + margin_m)
    W, H = layout.outline_m
    return (-margin_m, -margin_m, W + margin_m, H + margin_m)


def room_prims(layout: Layout, storey: int, labels: bool = True, alpha: float = 1.0,
               scale_px_per_m: float = 40.0) -> list[Prim]:
    """Rooms of one storey, coloured by kind, with name and area (m²) at each room's largest part."""
    out: list[Prim] = []
    for i in layout.storey_rooms(storey):
        r = layout.rooms[i]
        for p in r.parts:
            out.append(rect_poly(p, fill=room_colour(r.kind), stroke="#8a8f98", width_px=1, alpha=alpha))
    if labels:
        for i in layout.storey_rooms(storey):
            r = layout.rooms[i]
            big = max(r.parts, key=lambda p: (p[2] - p[0]) * (p[3] - p[1]))
            cx, cy = (big[0] + big[2]) / 2, (big[1] + big[3]) / 2
            dy = 7.0 / scale_px_per_m   # the two lines 14 px apart, about the centre
            out.append(Text((cx, cy + dy), r.name, color="#111", size_px=12))
            out.append(Text((cx, cy - dy), f"{r.area_m2:.1f} m²", color="#444", size_px=11))
    return out


def wall_prims(layout: Layout, storey: int, width_px: float, faint: bool = False) -> list[Prim]:
    return [segment((w.x0, w.y0), (w.x1, w.y1), WALL_FAINT if faint else WALL, width_px)
            for w in wall_segments(layout, storey)]


def panel_prims(casting: CastingResult, storey: int, optimized: bool = True) -> list[Prim]:
    """Panels on the wall faces (§6): grey, cut ones red, each outlined in white."""
    return [rect_poly((x0, y0, x1, y1), fill=PANEL_CUT if cut else PANEL, stroke="#ffffff", width_px=0.6)
            for x0, y0, x1, y1, cut in panel_strips(casting, storey, optimized)]


def iso_prims(layout: Layout, storey: int, casting: Optional[CastingResult]) -> list[Prim]:
    floor, boxes = iso_walls(layout, storey, casting=casting)
    out: list[Prim] = [Poly(tuple(map(tuple, floor)), fill="#f4f1ea")]
    for b in boxes:   # painter's order: far to near, each wall with its panels
        for face, colour in zip(b["faces"], b["colours"]):
            out.append(Poly(tuple(map(tuple, face)), fill=colour, stroke="#6b665e", width_px=0.6))
        for quad, cut in b["panels"]:
            out.append(Poly(tuple(map(tuple, quad)), fill=PANEL_CUT if cut else "#c9c4bb", stroke="#7d776d",
                            width_px=0.6))
    return out


def scene(document: Layout, result: Optional[LayoutResult], view: PrecastView,
          scale_px_per_m: float = 40.0) -> list[Prim]:
    """What the layout canvas shows (world metres; line widths in px at ``scale_px_per_m``).

    Parameters
    ----------
    document : Layout or None
        The layout shown (see :func:`shown_layout`); ``None`` draws nothing.
    result : LayoutResult or None
        Its casting (Casting and 3D views) comes from here.
    view : PrecastView
        Mode, storey, selection, the wall being dragged.
    """
    if document is None:
        return []
    s = view.storey
    casting = result.casting if result is not None else None
    if view.mode == "3D":
        return iso_prims(document, s, casting)
    wall_px = max(2.0, document.program.wall_thickness_m * scale_px_per_m)
    if view.mode == "Steps" and view.step not in (None, 0) and result is not None \
            and view.step <= 2:   # the proxies of the first stages may overlap: see-through
        return room_prims(document, s, alpha=0.55, scale_px_per_m=scale_px_per_m)
    out = room_prims(document, s, scale_px_per_m=scale_px_per_m) + wall_prims(document, s, wall_px, faint=view.mode == "Casting")
    if view.mode == "Casting" and casting is not None:
        out += panel_prims(casting, s, optimized=view.casting != "Direct")
    return out + overlay(document, view)


def overlay(layout: Optional[Layout], view: PrecastView) -> list[Prim]:
    """The selected room (blue outline) and the wall being dragged (orange, at its offset)."""
    out: list[Prim] = []
    if layout is None or view.mode != "Layout":
        return out
    if view.selected:
        try:
            r = layout.room(view.selected)
        except KeyError:
            r = None
        if r is not None and r.storey == view.storey:
            out += [rect_poly(p, stroke=SELECTED, width_px=3) for p in r.parts]
    if view.drag is not None:
        seg, offset = view.drag
        dx, dy = (0.0, offset) if seg.is_horizontal else (offset, 0.0)
        out.append(segment((seg.x0 + dx, seg.y0 + dy), (seg.x1 + dx, seg.y1 + dy), DRAGGED, 4))
    return out


# ---- hit tests ----------------------------------------------------------------------------------

def hit_wall(layout: Layout, storey: int, x_m: float, y_m: float, tolerance_m: float) -> Optional[WallSegment]:
    """The inner wall segment nearest (x, y) within ``tolerance_m`` (outer walls follow the outline)."""
    return nearest_inner_wall(layout, storey, x_m, y_m, tolerance_m)


def hit_room(layout: Layout, storey: int, x_m: float, y_m: float) -> Optional[str]:
    """The smallest room of the storey with a part containing (x, y)."""
    best, best_area = None, math.inf
    for i in layout.storey_rooms(storey):
        r = layout.rooms[i]
        if any(p[0] <= x_m <= p[2] and p[1] <= y_m <= p[3] for p in r.parts) and r.area_m2 < best_area:
            best, best_area = r.name, r.area_m2
    return best


def hit(layout: Optional[Layout], storey: int, x_m: float, y_m: float, tolerance_m: float,
        tool: str = "drag"):
    """What a press at (x, y) grabs: ``("wall", segment)``, ``("room", name)`` or ``None``.

    Priority: the handle the active tool edits first — with the ``"drag"`` tool an inner wall
    within ``tolerance_m`` (the pointer on a room's side moves that side, not the room) —
    then the smallest room containing the point. With ``tool="pick"`` only rooms are hit.
    """
    if layout is None:
        return None
    if tool == "drag":
        w = hit_wall(layout, storey, x_m, y_m, tolerance_m)
        if w is not None:
            return ("wall", w)
    name = hit_room(layout, storey, x_m, y_m)
    return ("room", name) if name is not None else None


def wall_position_text(seg: WallSegment) -> str:
    """Where a wall is, in plain words: ``"x = 4.55 m, from y 0–6 m"``."""
    if seg.is_horizontal:
        return f"y = {seg.y0:.2f} m (x {min(seg.x0, seg.x1):.2f}–{max(seg.x0, seg.x1):.2f} m)"
    return f"x = {seg.x0:.2f} m (y {min(seg.y0, seg.y1):.2f}–{max(seg.y0, seg.y1):.2f} m)"


# ---- the connection graph -----------------------------------------------------------------------

GRAPH_BOX = (0.0, 0.0, 10.0, 8.0)


def graph_positions(program: Program, pos: tuple = ()) -> dict[str, tuple[float, float]]:
    """Node positions (graph units, in :data:`GRAPH_BOX`): stored ones, the rest on an ellipse."""
    known = dict(pos)
    names = [r.name for r in program.rooms]
    out = {}
    for k, n in enumerate(names):
        if n in known:
            out[n] = tuple(known[n])
        else:
            a = 2 * math.pi * k / max(1, len(names))
            out[n] = (5.0 + 3.6 * math.cos(a), 4.0 + 3.0 * math.sin(a))
    return out


def node_radius_px(program: Program, name: str) -> float:
    total = max(sum(r.area_m2 for r in program.rooms), 1.0)
    return 6 + 22 * math.sqrt(program.room(name).area_m2 / total)


def graph_hit(program: Program, pos: dict, x: float, y: float, tolerance: float) -> Optional[str]:
    """The node nearest (x, y) within ``tolerance`` graph units."""
    best, dist = None, tolerance
    for n, (px, py) in pos.items():
        d = math.hypot(px - x, py - y)
        if d < dist:
            best, dist = n, d
    return best


LABEL_SIZE_PX = 11
LABEL_CHAR_PX = 0.62 * LABEL_SIZE_PX   # a sans-serif letter's mean advance, with room for wide ones
LABEL_PAD_PX = 3


def graph_label_box(program: Program, pos: dict, name: str, scale_px_per_unit: float = 36.0):
    """The plate behind a room's name (graph units): centred under its disc, as wide as the name."""
    x, y = pos[name]
    s = float(scale_px_per_unit)
    cy = y - (node_radius_px(program, name) + 8) / s
    half_w = (LABEL_CHAR_PX * len(name) / 2 + LABEL_PAD_PX) / s
    half_h = (LABEL_SIZE_PX / 2 + LABEL_PAD_PX) / s
    return (x - half_w, cy - half_h, x + half_w, cy + half_h)


def graph_scene(program: Program, pos: dict, missing=(), pick: Optional[str] = None,
                scale_px_per_unit: float = 36.0) -> list[Prim]:
    """Connections (red where the layout misses them) and rooms as discs sized by area,
    each with its whole name under it (never cut).

    Draw order, so that a name stays readable wherever the lines run: connections first,
    each stopping at the rim of the two discs it joins; then the discs; then a white plate
    behind every name (covering any line that passes under it); then the names.
    """
    from lib.views.draw import Circle
    miss = set(map(frozenset, missing))
    out: list[Prim] = []
    s = float(scale_px_per_unit)
    for a, b in program.adjacency:
        bad = frozenset((a, b)) in miss
        (ax, ay), (bx, by) = pos[a], pos[b]
        d = math.hypot(bx - ax, by - ay)
        ra, rb = node_radius_px(program, a) / s, node_radius_px(program, b) / s
        if d <= ra + rb:
            continue   # the discs touch: there is no line to see between them
        ux, uy = (bx - ax) / d, (by - ay) / d
        out.append(segment((ax + ux * ra, ay + uy * ra), (bx - ux * rb, by - uy * rb),
                           PANEL_CUT if bad else "#6b7a90", 2.5 if bad else 2, dash=bad))
    for r in program.rooms:
        rad = node_radius_px(program, r.name)
        out.append(Circle(pos[r.name], rad, fill=room_colour(r.kind), stroke="#333", width_px=1))
        if r.name == pick:
            out.append(Circle(pos[r.name], rad + 4, stroke=SELECTED, width_px=3))
    for r in program.rooms:   # a plate under each name: lines pass under it, never through the letters
        out.append(rect_poly(graph_label_box(program, pos, r.name, s), fill="#ffffff"))
    for r in program.rooms:   # the whole name under its disc (never cut, never over the edge)
        x, y = pos[r.name]
        out.append(Text((x, y - (node_radius_px(program, r.name) + 8) / s), r.name, color="#111",
                        size_px=LABEL_SIZE_PX))
    return out


# ---- the tab's state -------------------------------------------------------------------------

@dataclass(frozen=True)
class PrecastState:
    """Everything the Precast tab shows.

    ``program`` is the document; ``result`` the latest solver result (its ``layout`` is the
    layout document); ``pending`` the layout a drag or swap produced, shown while it is being
    optimized; ``view`` the view state; ``keep_outline`` whether casting may move the outer walls;
    ``variations`` the results of Variations; ``busy`` what is running; ``message`` the tab's
    last message as ``(level, text)``; ``outline_before`` is ``(shown, kept)`` after Keep the
    outline was ticked: the result shown before ticking it and the one ticking it gave, so the
    cut panels are compared with what was on screen and unticking brings ``shown`` back;
    ``zoom`` the layout canvas's view transform as the person left it, ``((box, mode), transform)``
    with the box (m) and mode it was set on: while the canvas shows another box or mode (a new
    outline, the 3D view) it fits that one, as it always did.
    """

    program: Program
    result: Optional[LayoutResult] = None
    pending: Optional[Layout] = None
    view: PrecastView = field(default_factory=PrecastView)
    keep_outline: bool = False
    variations: tuple = ()
    busy: str = ""
    message: tuple = ("info", "")
    outline_before: Optional[tuple] = None
    zoom: Optional[tuple] = None

    @property
    def layout(self) -> Optional[Layout]:
        """The layout on the canvas right now (the moved one while it is optimized)."""
        return shown_layout(self.result, self.view, self.pending)[0]

    @property
    def fitted_to(self) -> tuple:
        """The box (m) and mode the layout canvas fits: ``zoom`` applies while they stay."""
        return view_box(self.layout, self.view), self.view.mode

    def transform(self, width_px: int, height_px: int) -> ViewTransform:
        """The layout canvas's view transform: the zoom kept for what is shown, else the fit."""
        key = self.fitted_to
        if self.zoom is not None and self.zoom[0] == key:
            return self.zoom[1]
        return ViewTransform.fit(key[0], width_px, height_px)

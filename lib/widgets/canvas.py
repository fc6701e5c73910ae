"""The canvas base every editor builds on: layered ipycanvas, metres, gestures, redraw-on-connect.

Layers (bottom to top): ``grid``, ``plan``, ``overlay``, ``interaction``; the top layer gets
the mouse. All drawing goes through ``redraw()``, which clears the layers and replays the
registered draw functions inside one ``hold_canvas()`` batch, so a view is fully described
by ``redraw()`` — which is what a browser that connects late (Voila) needs.

Input a desktop drawing program has: the wheel zooms about the last pointer position (ipycanvas
sends only the wheel's deltas, so the position is kept from ``mouse_move``), and on a focused
canvas (it takes focus on mouse-down) Delete/Backspace, Ctrl+Z, Ctrl+Shift+Z / Ctrl+Y, Escape and
the arrows are turned into actions (``key_action``). Pages register ``on_key(fn)`` and
``on_wheel(fn)``; a handler that returns True has handled the event, otherwise the default
applies: named actions registered with ``on_action`` (``"delete"``, ``"undo"``, ``"redo"``,
``"cancel"``, ``"nudge"``), then the view's own (Escape drops the active drag, arrows pan, ``+``/``-``
zoom, ``0`` fits).

Voila pitfall (measured, see FACTS.md): commands sent before the page connects are lost,
and ipycanvas's shared canvas manager keeps ``_current_canvas`` so it never re-sends the
canvas switch; later draws fail in the browser and the canvas stays blank. On every
``client_ready`` we therefore reset that private attribute (ipycanvas is pinned) and redraw.
"""
from __future__ import annotations

import logging
import math
import time
from typing import Callable, Optional

import ipywidgets as W
from ipycanvas import MultiCanvas, hold_canvas

from lib.views.interaction import DEFAULT_GRID_M, DragMachine, ViewTransform, snap

log = logging.getLogger(__name__)

LAYERS = ("grid", "plan", "overlay", "interaction")
WHEEL_STEP = 1.0015          # zoom factor per pixel of wheel delta (a notch of 100 px ≈ 1.16×)
WHEEL_MAX_FACTOR = 2.0       # one event never zooms more than this (trackpads send large deltas)
ARROWS = {"ArrowLeft": (-1, 0), "ArrowRight": (1, 0), "ArrowUp": (0, 1), "ArrowDown": (0, -1)}
PAN_STEP_PX = 40


def key_action(key: str, shift: bool = False, ctrl: bool = False, meta: bool = False) -> Optional[str]:
    """The action a key press on the canvas asks for, or None.

    >>> key_action("z", ctrl=True), key_action("Z", shift=True, ctrl=True), key_action("y", meta=True)
    ('undo', 'redo', 'redo')
    >>> key_action("Backspace"), key_action("Escape"), key_action("ArrowUp")
    ('delete', 'cancel', 'nudge')
    """
    command = ctrl or meta   # Ctrl on Linux and Windows, Cmd on a Mac
    k = key.lower() if len(key) == 1 else key
    if command and k == "z":
        return "redo" if shift else "undo"
    if command and k == "y":
        return "redo"
    if command:
        return None
    if key in ("Delete", "Backspace"):
        return "delete"
    if key == "Escape":
        return "cancel"
    if key in ARROWS:
        return "nudge"
    return None


def undo_or_redo(page, key: str, shift: bool = False, ctrl: bool = False, meta: bool = False) -> bool:
    """Call ``page.undo()`` or ``page.redo()`` for Ctrl+Z, Ctrl+Shift+Z or Ctrl+Y; True if it was one."""
    action = key_action(key, shift, ctrl, meta)
    if action == "undo":
        page.undo()
    elif action == "redo":
        page.redo()
    return action in ("undo", "redo")


def canvas_input(view: "CanvasView", on_key: Callable[[str, bool, bool, bool], bool],
                 report: Callable[[str], None]) -> None:
    """A page's keys on a focused canvas, per the shell's contract: ``on_key(key, shift, ctrl, meta)``
    returns True when it handled the key; one that raises is reported by ``report(text)`` and
    counts as handled (a key must never raise into the comm). The wheel zooms about the pointer
    through the view itself (``CanvasView.wheel_zoom``).
    """
    def safe_key(key, shift=False, ctrl=False, meta=False):
        try:
            return bool(on_key(key, bool(shift), bool(ctrl), bool(meta)))
        except Exception as exc:
            log.exception("key %s failed", key)
            report(f"{key} failed: {exc}")
            return True

    view.on_key(safe_key)


MOVE_INTERVAL_S = 1 / 60   # drags: at most one handled move per frame
HOVER_INTERVAL_S = 1 / 15  # hover (no button): the browser sends every mousemove


class CanvasView:
    """A layered canvas in world coordinates (metres, y up) with gestures.

    Parameters
    ----------
    width_px, height_px : int
        Canvas size in pixels (fixed: a canvas in a box stretches otherwise).
    grid_m : float
        Snap and grid spacing in metres.
    on_error : callable, optional
        ``on_error(action, exc)`` when a mouse or draw callback raises; the view keeps going.
    """

    def __init__(self, width_px: int = 760, height_px: int = 520, grid_m: float = DEFAULT_GRID_M,
                 on_error: Optional[Callable[[str, BaseException], None]] = None):
        self.width_px = int(width_px)
        self.height_px = int(height_px)
        self.grid_m = grid_m
        self.draw_grid = True
        self.on_error = on_error
        self.canvas = MultiCanvas(len(LAYERS), width=self.width_px, height=self.height_px,
                                  layout=W.Layout(width=f"{self.width_px}px", height=f"{self.height_px}px",
                                                  min_width=f"{self.width_px}px", border="1px solid #ccd"))
        self._layers = {name: self.canvas[i] for i, name in enumerate(LAYERS)}
        self.transform = ViewTransform.fit((0, 0, 10, 8), self.width_px, self.height_px)
        self.home_box = (0.0, 0.0, 10.0, 8.0)
        self._draws: list[tuple[Optional[str], Callable]] = []
        self._mouse: list[Callable] = []
        self.machine = DragMachine()
        self.pan_mode = False
        self._pan_origin = None
        self._last_move_t = 0.0
        self._pending_move: Optional[tuple[float, float]] = None
        self.redraw_count = 0
        self.connected = False
        self.pointer_px: tuple[float, float] = (self.width_px / 2, self.height_px / 2)
        self._key_hooks: list[Callable[[str, bool, bool, bool], bool]] = []
        self._wheel_hooks: list[Callable[[float, float], bool]] = []
        self._actions: dict[str, Callable] = {}
        self._on_transform: Optional[Callable[[ViewTransform], None]] = None

        top = self._layers["interaction"]
        top.on_mouse_down(lambda x, y: self._feed("down", x, y))
        top.on_mouse_move(lambda x, y: self._feed("move", x, y))
        top.on_mouse_up(lambda x, y: self._feed("up", x, y))
        top.on_mouse_out(lambda x, y: self._feed("out", x, y))
        top.on_mouse_wheel(lambda dx, dy: self._safe("Zoom", lambda: self._wheel(dx, dy)))
        top.on_key_down(lambda key, shift, ctrl, meta: self._safe("That key", lambda: self._key(key, shift, ctrl, meta)))
        top.on_client_ready(self._client_ready)

        def button(label, tip, fn):
            b = W.Button(description=label, tooltip=tip, layout=W.Layout(width="auto"))
            b.on_click(lambda _b: self._safe("zoom", fn))
            return b

        self.pan_toggle = W.ToggleButton(value=False, description="Pan", tooltip="Drag to pan the view",
                                         layout=W.Layout(width="auto"))
        self.pan_toggle.observe(lambda ch: setattr(self, "pan_mode", bool(ch["new"])), names="value")
        self.toolbar = W.HBox([button("Zoom +", "Zoom in", lambda: self.zoom(1.25)),
                               button("Zoom −", "Zoom out", lambda: self.zoom(0.8)),
                               button("Fit", "Fit the drawing", lambda: self.fit(self.home_box)),
                               self.pan_toggle])
        self.widget = W.VBox([self.canvas, self.toolbar])

    # ---- layers and drawing --------------------------------------------------------------
    def layer(self, name: str):
        return self._layers[name]

    def on_draw(self, fn: Callable[["CanvasView"], None], layer: Optional[str] = None) -> None:
        """Register ``fn(view)``; with ``layer`` it runs only when that layer is redrawn."""
        self._draws.append((layer, fn))

    def redraw(self, *layers: str) -> None:
        """Clear and redraw the given layers (all by default) in one batch."""
        names = layers or LAYERS
        with hold_canvas():
            for name in names:
                self._layers[name].clear()
            if "grid" in names and self.draw_grid:
                self._draw_grid()
            for layer, fn in self._draws:
                if layer is None and len(names) < len(LAYERS) and "plan" not in names:
                    continue  # whole-view drawers run when the plan is redrawn
                if layer is not None and layer not in names:
                    continue
                try:
                    fn(self)
                except Exception as exc:  # a broken overlay must not blank the canvas
                    log.exception("draw callback failed")
                    if self.on_error:
                        self.on_error("Drawing", exc)
        self.redraw_count += 1

    def _draw_grid(self) -> None:
        c = self._layers["grid"]
        x0, y1 = self.transform.to_world(0, 0)
        x1, y0 = self.transform.to_world(self.width_px, self.height_px)
        s = self.transform.scale_px_per_m
        step = 1.0
        while step * s < 12:
            step *= 5 if str(step)[0] == "1" else 2
        while step * s > 120 and step > self.grid_m:
            step /= 2
        xs = []
        i = math.floor(x0 / step)
        while i * step <= x1:
            px, _ = self.transform.to_screen(i * step, 0)
            xs.append((px, 0, px, self.height_px))
            i += 1
        j = math.floor(y0 / step)
        while j * step <= y1:
            _, py = self.transform.to_screen(0, j * step)
            xs.append((0, py, self.width_px, py))
            j += 1
        c.fill_style = "#fbfcfe"
        c.fill_rect(0, 0, self.width_px, self.height_px)
        if xs:
            c.stroke_style = "#e3e8f0"
            c.line_width = 1
            self._stroke_segments(c, xs)

    @staticmethod
    def _stroke_segments(c, segs) -> None:
        c.begin_path()
        for x0, y0, x1, y1 in segs:
            c.move_to(x0, y0)
            c.line_to(x1, y1)
        c.stroke()

    # ---- view control ----------------------------------------------------------------------
    def on_transform(self, fn: Callable[[ViewTransform], None]) -> None:
        """Hand every zoom, pan and fit to ``fn(transform)`` instead of applying it here: a page
        that holds the view transform in its state commits it, and its render sets ``transform``
        and redraws (so zoom and pan are kept, undone and saved like any other setting)."""
        self._on_transform = fn

    def set_transform(self, transform: ViewTransform) -> None:
        """A new zoom or pan: to the page that holds it (``on_transform``), else applied and drawn."""
        if self._on_transform is not None:
            self._on_transform(transform)
            return
        self.transform = transform
        self.redraw()

    def fit(self, box_m) -> None:
        self.home_box = tuple(box_m)
        self.set_transform(ViewTransform.fit(box_m, self.width_px, self.height_px))

    def zoom(self, factor: float, about_px: Optional[tuple[float, float]] = None) -> None:
        about = about_px or (self.width_px / 2, self.height_px / 2)
        self.set_transform(self.transform.zoomed(factor, about))

    def snap(self, value_m: float) -> float:
        return snap(value_m, self.grid_m)

    def tolerance_m(self, px: float = 6.0) -> float:
        return self.transform.length_to_world(px)

    # ---- mouse --------------------------------------------------------------------------------
    def on_mouse(self, fn: Callable[[str, float, float, dict], None]) -> None:
        """Register ``fn(kind, x_m, y_m, event)`` for gestures (see ``lib.interaction.DragMachine``)."""
        self._mouse.append(fn)

    def simulate(self, event: str, x_px: float, y_px: float, **extra) -> None:
        """Send a browser-shaped message to the top layer (tests, scripted demos)."""
        self._layers["interaction"]._handle_custom_msg({"event": event, "x": x_px, "y": y_px, **extra}, [])

    # ---- wheel and keys -----------------------------------------------------------------------
    def on_wheel(self, fn: Callable[[float, float], bool]) -> None:
        """Register ``fn(dx, dy) -> bool`` (wheel deltas in pixels); False lets the view zoom."""
        self._wheel_hooks.append(fn)

    def on_key(self, fn: Callable[[str, bool, bool, bool], bool]) -> None:
        """Register ``fn(key, shift, ctrl, meta) -> bool``; False lets the default action apply."""
        self._key_hooks.append(fn)

    def on_action(self, name: str, fn: Callable) -> None:
        """The default for a key action: ``"delete"``, ``"undo"``, ``"redo"``, ``"cancel"`` take no
        argument; ``"nudge"`` takes ``(dx_m, dy_m)``, one snap step (ten with Shift)."""
        self._actions[name] = fn

    def _wheel(self, dx: float, dy: float) -> None:
        for fn in self._wheel_hooks:
            if fn(dx, dy):
                return
        self.wheel_zoom(dy)

    def wheel_zoom(self, dy: float) -> None:
        """Zoom about the last pointer position: wheel down (dy > 0) zooms out."""
        factor = WHEEL_STEP ** (-float(dy))
        factor = min(max(factor, 1 / WHEEL_MAX_FACTOR), WHEEL_MAX_FACTOR)
        if factor != 1.0:
            self.zoom(factor, self.pointer_px)

    def _key(self, key: str, shift: bool, ctrl: bool, meta: bool) -> None:
        for fn in self._key_hooks:
            if fn(key, shift, ctrl, meta):
                return
        action = key_action(key, shift, ctrl, meta)
        if action == "nudge":
            sx, sy = ARROWS[key]
            step = self.grid_m * (10 if shift else 1)
            if "nudge" in self._actions:
                self._actions["nudge"](sx * step, sy * step)
            else:
                self.set_transform(self.transform.panned(-sx * PAN_STEP_PX, sy * PAN_STEP_PX))
            return
        if action is not None and action in self._actions:
            self._actions[action]()
            return
        if action == "cancel":
            self.cancel_gesture()
        elif key in ("+", "="):
            self.zoom(1.25, self.pointer_px)
        elif key in ("-", "_"):
            self.zoom(0.8, self.pointer_px)
        elif key == "0":
            self.fit(self.home_box)

    def cancel_gesture(self) -> None:
        """Escape: drop the press or drag in progress; handlers get a ``"cancel"`` gesture."""
        if self.machine.state == "idle":
            return
        self.machine.state = "idle"
        self._pending_move = None
        self._pan_origin = None
        x_px, y_px = self.pointer_px
        x_m, y_m = self.transform.to_world(x_px, y_px)
        for fn in self._mouse:
            fn("cancel", x_m, y_m, {"x_px": x_px, "y_px": y_px, "start_px": self.machine.start_px})
        self.redraw("overlay", "interaction")

    def _feed(self, kind: str, x_px: float, y_px: float) -> None:
        self.pointer_px = (x_px, y_px)
        if kind == "move":
            now = time.monotonic()
            interval = HOVER_INTERVAL_S if self.machine.state == "idle" else MOVE_INTERVAL_S
            if now - self._last_move_t < interval:
                self._pending_move = (x_px, y_px)  # handled before the next press/release
                return
            self._last_move_t = now
            self._pending_move = None
        elif self._pending_move is not None and kind in ("up", "out"):
            px, py = self._pending_move
            self._pending_move = None
            if self.machine.state != "idle":
                self._dispatch("move", px, py)
        self._dispatch(kind, x_px, y_px)

    def _dispatch(self, kind: str, x_px: float, y_px: float) -> None:
        gestures = self.machine.feed(kind, x_px, y_px)
        if self.pan_mode:
            self._pan(gestures, x_px, y_px)
            return
        x_m, y_m = self.transform.to_world(x_px, y_px)
        event = {"x_px": x_px, "y_px": y_px, "start_px": self.machine.start_px}
        for g in gestures:
            for fn in self._mouse:
                try:
                    fn(g, x_m, y_m, event)
                except Exception as exc:
                    log.exception("mouse callback failed")
                    self.machine.state = "idle"
                    if self.on_error:
                        self.on_error("That action", exc)
                    return

    def _pan(self, gestures, x_px, y_px) -> None:
        for g in gestures:
            if g == "down":
                self._pan_origin = (x_px, y_px, self.transform)
            elif g == "drag" and self._pan_origin:
                ox, oy, t0 = self._pan_origin
                self.set_transform(t0.panned(x_px - ox, y_px - oy))
            elif g == "up":
                self._pan_origin = None

    # ---- Voila: the browser connected (first load or reload) ---------------------------------
    def _client_ready(self) -> None:
        self.connected = True
        for c in self._layers.values():
            c._canvas_manager._current_canvas = None
        self.redraw()

    def _safe(self, what: str, fn) -> None:
        try:
            fn()
        except Exception as exc:
            log.exception("%s failed", what)
            if self.on_error:
                self.on_error(what, exc)

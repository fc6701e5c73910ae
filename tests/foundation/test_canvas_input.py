"""Wheel and keys on the canvas, driven by ipycanvas's own messages (no browser)."""
import pytest

from lib.widgets.canvas import CanvasView, key_action


def view():
    v = CanvasView(400, 300)
    v.fit((0, 0, 10, 8))
    return v


def msg(v, event, **kw):
    v.layer("interaction")._handle_custom_msg({"event": event, **kw}, [])


def test_wheel_zooms_about_the_last_pointer_position():
    v = view()
    msg(v, "mouse_move", x=100, y=80)
    before = v.transform.to_world(100, 80)
    s0 = v.transform.scale_px_per_m
    msg(v, "mouse_wheel", x=0, y=-100)        # wheel up: zoom in
    assert v.transform.scale_px_per_m == pytest.approx(s0 * 1.0015 ** 100, rel=1e-9)
    assert v.transform.to_world(100, 80) == pytest.approx(before, abs=1e-9)   # the point under the pointer stays
    msg(v, "mouse_wheel", x=0, y=100)         # and back
    assert v.transform.scale_px_per_m == pytest.approx(s0, rel=1e-9)


def test_one_wheel_event_zooms_at_most_twice():
    v = view()
    s0 = v.transform.scale_px_per_m
    msg(v, "mouse_wheel", x=0, y=-100000)
    assert v.transform.scale_px_per_m == pytest.approx(2 * s0)


def test_a_wheel_hook_that_handles_the_event_stops_the_zoom():
    v = view()
    seen = []
    v.on_wheel(lambda dx, dy: seen.append((dx, dy)) or True)
    s0 = v.transform.scale_px_per_m
    msg(v, "mouse_wheel", x=3, y=-50)
    assert seen == [(3, -50)] and v.transform.scale_px_per_m == s0


@pytest.mark.parametrize("key, shift, ctrl, meta, action", [
    ("Delete", False, False, False, "delete"), ("Backspace", False, False, False, "delete"),
    ("z", False, True, False, "undo"), ("Z", True, True, False, "redo"), ("y", False, True, False, "redo"),
    ("z", False, False, True, "undo"), ("Escape", False, False, False, "cancel"),
    ("ArrowLeft", False, False, False, "nudge"), ("a", False, False, False, None), ("c", False, True, False, None)])
def test_key_actions(key, shift, ctrl, meta, action):
    assert key_action(key, shift, ctrl, meta) == action


def test_keys_call_the_registered_actions_and_hooks_come_first():
    v = view()
    calls = []
    for name in ("delete", "undo", "redo"):
        v.on_action(name, lambda name=name: calls.append(name))
    v.on_action("nudge", lambda dx, dy: calls.append(("nudge", dx, dy)))
    for key, shift, ctrl in (("Delete", False, False), ("z", False, True), ("Z", True, True), ("y", False, True),
                             ("ArrowUp", False, False), ("ArrowLeft", True, False)):
        msg(v, "key_down", key=key, shift_key=shift, ctrl_key=ctrl, meta_key=False)
    assert calls == ["delete", "undo", "redo", "redo", ("nudge", 0, v.grid_m), ("nudge", -10 * v.grid_m, 0)]
    v.on_key(lambda key, shift, ctrl, meta: key == "Delete")
    msg(v, "key_down", key="Delete", shift_key=False, ctrl_key=False, meta_key=False)
    assert len(calls) == 6   # the hook took Delete: the default did not run


def test_escape_cancels_the_drag_in_progress():
    v = view()
    gestures = []
    v.on_mouse(lambda kind, x, y, ev: gestures.append(kind))
    msg(v, "mouse_down", x=100, y=100)
    msg(v, "mouse_move", x=140, y=100)
    import time
    time.sleep(0.05)
    msg(v, "mouse_move", x=160, y=100)
    assert "drag" in gestures
    msg(v, "key_down", key="Escape", shift_key=False, ctrl_key=False, meta_key=False)
    assert gestures[-1] == "cancel" and v.machine.state == "idle"
    msg(v, "mouse_up", x=160, y=100)
    assert "drag_end" not in gestures


def test_arrows_pan_when_no_page_takes_them():
    v = view()
    before = v.transform.to_world(200, 150)
    msg(v, "key_down", key="ArrowRight", shift_key=False, ctrl_key=False, meta_key=False)
    after = v.transform.to_world(200, 150)
    assert after[0] > before[0] and after[1] == pytest.approx(before[1])

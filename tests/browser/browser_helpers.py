"""Helpers the browser tests share: waiting for what a page shows, and a drag a person makes."""
import time


def wait_until(fn, timeout_s=30.0, what="the condition", loading=False):
    """Poll ``fn`` every 0.1 s until it returns something true, and return that.

    With ``loading``, an exception of ``fn`` means "not yet" (a page still navigating has no
    document to evaluate in); otherwise it fails the wait at once."""
    deadline = time.monotonic() + timeout_s
    value = None
    while time.monotonic() < deadline:
        try:
            value = fn()
        except Exception:
            if not loading:
                raise
            value = None
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"{what} did not happen within {timeout_s:.0f} s (last: {value!r})")


def real_drag(page, a, b, steps=12):
    """Press at ``a``, move to ``b`` in ``steps`` real mouse moves, release (page pixels)."""
    page.mouse.move(*a)
    page.mouse.down()
    for k in range(1, steps + 1):
        page.mouse.move(a[0] + (b[0] - a[0]) * k / steps, a[1] + (b[1] - a[1]) * k / steps)
        time.sleep(0.03)
    page.mouse.up()


# Boxes of the canvases on screen at least ``min`` px wide (a hidden tab's canvas has no box).
_CANVAS_BOXES_JS = """(min) => [...document.querySelectorAll('canvas')]
    .map(c => c.getBoundingClientRect())
    .filter(r => r.width >= min && r.height >= min && r.bottom > 0 && r.top < innerHeight)
    .map(r => ({x: r.x, y: r.y, width: r.width, height: r.height}))"""


def canvas_ink(page, min_px: int = 100) -> int:
    """Inked pixels of the most drawn canvas on screen, read from the screen itself.

    A screenshot of each canvas's box sees a 2D canvas and a WebGL one alike (a WebGL canvas
    has no 2D context to read, and its drawing buffer may be cleared once composited); a pixel
    counts when a channel is below 200, on every fourth pixel."""
    import io

    import numpy as np
    from PIL import Image
    best = 0
    for box in page.evaluate(_CANVAS_BOXES_JS, min_px):
        png = page.screenshot(clip=box)
        px = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))[::2, ::2]
        best = max(best, int((px < 200).any(axis=2).sum()))
    return best

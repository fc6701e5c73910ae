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


def choose(app_page, label: str) -> None:
    """Choose an Examples entry by its text (the menu writes its spaces as no-break spaces)."""
    select = app_page.page.locator(".widget-dropdown:has(label:text-is('Examples')) select")
    wait_until(lambda: select.evaluate("(el, t) => [...el.options].some(o => o.textContent.replace(/\\u00a0/g, ' ') === t)",
                                       label), 20, f"{label!r} in the menu")
    k = select.evaluate("(el, t) => [...el.options].findIndex(o => o.textContent.replace(/\\u00a0/g, ' ') === t)", label)
    select.select_option(index=k)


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


def canvas_layers(page, width_px: int, height_px: int):
    """The visible canvases of ``width_px`` × ``height_px`` (one view's stacked layers), as BGRA
    pixels one above the other; None before they are there. Each comes over as a PNG from the
    browser, far faster than its pixels as a list (0.01 s against 30–60 s on a loaded machine)."""
    import base64

    import cv2
    import numpy as np
    urls = page.evaluate("""([w, h]) => Array.from(document.querySelectorAll('canvas')).filter(c =>
        c.width == w && c.height == h && c.offsetParent !== null).map(c => c.toDataURL('image/png'))""",
                         [width_px, height_px])
    if not urls:
        return None
    return np.concatenate([cv2.imdecode(np.frombuffer(base64.b64decode(u.split(",", 1)[1]), np.uint8),
                                        cv2.IMREAD_UNCHANGED) for u in urls], axis=0)


def differs(a, b) -> float:
    """The fraction of pixels that differ between two pictures of the same size."""
    import numpy as np
    return float(np.mean(np.any(a != b, axis=2)))


def settled(read, what: str = "the canvas", timeout_s: float = 60.0):
    """``read()``'s picture once two reads 0.5 s apart are the same and it has ink (a background
    result may still be drawing): the picture to compare with."""
    import numpy as np
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        now = read()
        if now is not None and last is not None and np.any(now[..., 3]) and differs(now, last) == 0:
            return now
        last = now
        time.sleep(0.5)
    raise AssertionError(f"{what} never settled within {timeout_s:.0f} s")

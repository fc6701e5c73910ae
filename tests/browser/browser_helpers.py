"""Helpers the browser tests share: waiting for what a page shows, and a drag a person makes."""
import time


def wait_until(fn, timeout_s=30.0, what="the condition"):
    """Poll ``fn`` every 0.1 s until it returns something true, and return that."""
    deadline = time.monotonic() + timeout_s
    value = None
    while time.monotonic() < deadline:
        value = fn()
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

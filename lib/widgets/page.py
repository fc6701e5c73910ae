"""The contract between the app shell and each tool's tab, and the callback guard.

Exceptions raised in widget callbacks are invisible in Voila (no page, console or server
log shows them), so every callback goes through ``guarded``: it logs the traceback, shows
what failed in the status line in plain words, and lets the document stay as it was.
"""
from __future__ import annotations

import functools
import logging
import threading
import time
from typing import Callable, Optional

import ipywidgets as W

from lib.model import DocumentError

log = logging.getLogger("archistat")


def plain_message(exc: BaseException) -> str:
    """One sentence for the user: the message of an expected error, the type for a bug."""
    if isinstance(exc, (DocumentError, ValueError, KeyError, FileNotFoundError, TimeoutError)):
        text = str(exc).strip("'\"") or type(exc).__name__
    else:
        text = f"internal error ({type(exc).__name__}: {exc}); the document was not changed"
    return text if len(text) < 400 else text[:397] + "..."


def guard(report: Callable[[str], None], action: str):
    """Decorator: run a callback, report ``"<action> failed: <why>"`` instead of raising."""
    def wrap(fn):
        @functools.wraps(fn)
        def inner(*args, **kwargs):
            try:
                return fn(*args, **kwargs)
            except Exception as exc:
                log.exception("%s failed", action)
                report(f"{action} failed: {plain_message(exc)}")
                return None
        return inner
    return wrap


def take_upload(upload, change, use: Callable[[bytes, str], None], default_name: str = "file") -> None:
    """Pass a FileUpload's new file to ``use(data, name)``, then clear the widget so the same
    file can be chosen again (clearing fires the observer once more, with no files)."""
    files = change["new"]
    if not files:
        return
    f = files[0]
    try:
        use(bytes(f["content"]), f.get("name", default_name))
    finally:
        upload.value = ()


class Page:
    """A tab of the app. Subclasses set ``title``, ``document_types`` and ``widget``."""

    title = "Page"
    document_types: tuple[str, ...] = ()

    def __init__(self, app):
        self.app = app
        self.widget = W.VBox()

    # -- to override ------------------------------------------------------------------------
    def set_document(self, doc) -> None:
        raise NotImplementedError

    def document(self):
        return None

    def new_document(self):
        return None

    def examples(self) -> list[tuple[str, str]]:
        return []

    def svg(self) -> Optional[str]:
        return None

    def png(self) -> Optional[bytes]:
        return None

    # -- helpers ------------------------------------------------------------------------------
    def status(self, message: str) -> None:
        self.app.status(message)

    def error(self, message: str) -> None:
        self.app.error(message)

    def changed(self) -> None:
        """Tell the shell the document changed (it refreshes Save)."""
        self.app.document_changed(self)

    def guarded(self, action: str):
        return guard(self.error, action)

    def run_in_background(self, fn: Callable, on_done: Callable, label: str) -> None:
        self.app.run_in_background(fn, on_done, label)


class BackgroundRunner:
    """One worker thread at a time, with an IntProgress, a Cancel button and a label.

    ``fn(progress, cancel)`` runs in the thread; ``progress(fraction, message)`` updates
    the bar; ``cancel`` is a ``threading.Event`` the solver polls. ``on_done(result)``
    runs after it returns (its exceptions are reported like any callback's).
    """

    def __init__(self, report_error: Callable[[str], None], report: Callable[[str], None]):
        self.report_error = report_error
        self.report = report
        self.bar = W.IntProgress(value=0, min=0, max=1000, layout=W.Layout(width="260px", visibility="hidden"))
        self.label = W.Label("")
        self.cancel_button = W.Button(description="Cancel", disabled=True, layout=W.Layout(width="auto"))
        self.cancel_button.on_click(lambda _b: self.cancel())
        self.widget = W.HBox([self.bar, self.cancel_button, self.label], layout=W.Layout(display="none"))
        self._thread: Optional[threading.Thread] = None
        self._cancel = threading.Event()

    @property
    def busy(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def cancel(self) -> None:
        self._cancel.set()
        self.label.value = "Cancelling…"

    def start(self, fn: Callable, on_done: Callable, label: str) -> Optional[threading.Thread]:
        if self.busy:
            self.report_error(f"{label}: another computation is still running; cancel it or wait")
            return None
        self._cancel = threading.Event()
        cancel = self._cancel
        self.bar.value = 0
        self.widget.layout.display = "flex"
        self.bar.layout.visibility = "visible"
        self.cancel_button.disabled = False
        self.label.value = f"{label}…"
        t0 = time.perf_counter()

        def progress(fraction: float, message: str = "") -> None:
            self.bar.value = int(1000 * min(max(fraction, 0.0), 1.0))
            if message:
                self.label.value = message

        def work():
            try:
                result = fn(progress, cancel)
            except Exception as exc:
                log.exception("%s failed", label)
                self.report_error(f"{label} failed: {plain_message(exc)}")
            else:
                try:
                    on_done(result)
                    extra = " (cancelled, best result so far)" if cancel.is_set() else ""
                    self.report(f"{label} finished in {time.perf_counter() - t0:.2f} s{extra}")
                except Exception as exc:
                    log.exception("%s result failed", label)
                    self.report_error(f"{label} failed: {plain_message(exc)}")
            finally:
                self.widget.layout.display = "none"
                self.bar.layout.visibility = "hidden"
                self.cancel_button.disabled = True
                self.label.value = ""

        self._thread = threading.Thread(target=work, name=f"archistat-{label}", daemon=True)
        self._thread.start()
        return self._thread

    def wait(self, timeout_s: float = 60.0) -> None:
        """Block until the current job ends (tests and scripts)."""
        if self._thread is not None:
            self._thread.join(timeout_s)


class FakeApp:
    """Stands in for the shell in page tests: records status lines and sent documents."""

    def __init__(self):
        self.messages: list[tuple[str, str]] = []
        self.sent: list = []
        self.runner = BackgroundRunner(self.error, self.status)

    def status(self, message: str) -> None:
        self.messages.append(("info", message))

    def error(self, message: str) -> None:
        self.messages.append(("error", message))

    def document_changed(self, page) -> None:
        self.messages.append(("changed", page.title))

    def send(self, doc) -> None:
        self.sent.append(doc)

    def run_in_background(self, fn, on_done, label) -> None:
        self.runner.start(fn, on_done, label)

    def wait(self, timeout_s: float = 60.0) -> None:
        self.runner.wait(timeout_s)

    @property
    def last(self) -> str:
        return self.messages[-1][1] if self.messages else ""

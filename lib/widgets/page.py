"""The page base every tab is built on, the contract with the app shell, the guard and the jobs.

A tab is a ``Page`` subclass that declares its state, its edits and its render:

- ``Page.__init__(app, state)`` holds one immutable ``state``; ``commit(edit)`` is the one way it
  changes (``edit`` is a new state or a function of the old one), keeping Undo as a bounded list
  of past states (``history``, ``future``; ``undo()``, ``redo()``), then calls ``render(state)``
  once, says the message and tells the shell (autosave, and the view settings a reload brings
  back when ``view_settings()`` changed). ``is_undo_step``, ``is_document_change``,
  ``noted`` and ``restored`` let a tab say which changes are undo steps, which are saved, where
  its message goes and what Undo keeps of the view.
- ``bind(widget, edit)`` turns a widget's change into an edit; render's own assignments to the
  widget are not read back (the re-entrancy guard lives here, once), and a refused edit draws
  the state again.
- ``guard(action)`` is the one decorator for callbacks: an exception becomes "<action> failed:
  <why>" in the tab's message and the state stays as it was.
- ``start_job(work, done, label)`` runs work on the page's ``BackgroundRunner`` with a token: a
  newer job cancels the older one, and an Undo, a Redo or ``drop_jobs()`` cancels it and drops its
  result without a word.

The shell knows pages only through this base: ``title``, ``document_types``, ``project_keys``,
``widget``, and ``set_document``, ``document``, ``new_document``, ``examples``, ``svg``, ``png``,
``project_parts``, ``set_project_parts``, ``exports``, ``view_settings``, ``set_view_settings``,
``on_show``; for messages and exercises ``can_undo`` (may "Ctrl+Z brings back your plan" be
said after a document replaced another), ``document_noun``, ``teach_document`` (the document an
exercise checks) and ``refuse_edit`` (put back the document before an edit of a locked part);
their defaults work for every tab. Every tab is made as ``cls(app)``. The page calls
``status``, ``error``, ``changed``, ``view_changed`` and ``run_in_background`` on the shell.
Messages belong to the page that sent them: the shell shows a page's message only while its
tab is active, and a page's next message replaces its last one (so a success clears an old
error).

Exceptions raised in widget callbacks are invisible in Voila (no page, console or server
log shows them), so every callback goes through ``guard``: it logs the traceback, shows
what failed in the tab's message in plain words, and lets the document stay as it was.
"""
from __future__ import annotations

import functools
import logging
import re
import threading
import time
from typing import Any, Callable, Optional

import ipywidgets as W

from lib.model import DocumentError

log = logging.getLogger("archistat")

#: Words a solver's ``status`` uses for a run that ended normally.
FINISHED_STATUSES = {"ok", "optimal", "converged", "finished", "feasible", "done", "success", "stable", "matched"}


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


def stop_reason(result: Any) -> str:
    """Why a solver run ended, in words, from its ``status`` (and ``reason``/``message``), or ""."""
    for attr in ("stop_reason", "reason", "message"):
        text = getattr(result, attr, None)
        if isinstance(text, str) and text.strip():
            return text.strip()
    status = getattr(result, "status", None)
    if isinstance(status, str) and status.strip() and status.lower() not in FINISHED_STATUSES:
        words = re.sub(r"[_-]+", " ", status.strip())
        return {"time limit": "it reached its time limit", "user limit": "it reached its iteration limit",
                "max iter": "it reached its iteration limit", "cancelled": "it was cancelled",
                "stalled": "the step no longer lowered the objective"}.get(words.lower(), words)
    return ""


class BuiltOnUse:
    """Widgets built the first time they are used, not with their owner.

    Every widget is a model the kernel opens on the page's connection at start; a page that opens
    with its side panels and progress rows folded away need not pay for them. A subclass names
    its deferred attributes in ``_BUILT_ON_USE`` (attribute → name of the method that builds
    them; a subclass's names add to its bases'); reading one builds its group, and
    ``built(attribute)`` says whether that happened.
    """

    _BUILT_ON_USE: dict[str, str] = {}

    def __getattr__(self, name: str):
        builder = next((c.__dict__["_BUILT_ON_USE"][name] for c in type(self).__mro__
                        if name in c.__dict__.get("_BUILT_ON_USE", {})), None)
        if builder is None:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        getattr(self, builder)()
        return self.__dict__[name]

    def built(self, name: str) -> bool:
        return name in self.__dict__


class BackgroundRunner(BuiltOnUse):
    """One page's worker thread, with an IntProgress, a Cancel button and a label.

    ``fn(progress, cancel)`` runs in a thread; ``progress(fraction, message)`` updates the bar;
    ``cancel`` is a ``threading.Event`` the solver polls. ``on_done(result)`` runs after it
    returns (its exceptions are reported like any callback's).

    A newer ``start`` cancels the running job: its cancel event is set, whatever it still
    returns is discarded (``on_done`` is never called for it, its progress is no longer shown)
    and the new job starts at once. A job that ends early says why: Cancel pressed, or the
    reason its result gives (``status``, ``reason``), unless ``on_done`` said it already.

    Parameters
    ----------
    report_error, report : callable
        ``report(text)`` for the page's messages.
    on_finished : callable, optional
        ``on_finished()`` after a job's result was taken (the shell autosaves then).
    """

    def __init__(self, report_error: Callable[[str], None], report: Callable[[str], None],
                 on_finished: Optional[Callable[[], None]] = None):
        self.report_error = report_error
        self.report = report
        self.on_finished = on_finished
        self._lock = threading.RLock()
        self._thread: Optional[threading.Thread] = None
        self._cancel = threading.Event()
        self._generation = 0
        self._user_cancelled = False
        self.superseded = 0   # jobs cancelled by a newer request (tests, benchmarks)
        self.messages_during_done = 0

    _BUILT_ON_USE = dict.fromkeys(("bar", "label", "cancel_button", "widget"), "_build_widgets")

    def _build_widgets(self) -> None:
        """The progress row, when its tab is first shown or its first job starts."""
        self.bar = W.IntProgress(value=0, min=0, max=1000, layout=W.Layout(width="200px"))
        self.label = W.Label("")
        self.cancel_button = W.Button(description="Cancel", disabled=True, layout=W.Layout(width="auto"))
        self.cancel_button.on_click(lambda _b: self.cancel())
        self.widget = W.HBox([self.bar, self.cancel_button, self.label],
                             layout=W.Layout(display="none", align_items="center"))
        self.widget.add_class("archistat-progress")

    @property
    def busy(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def cancel(self) -> None:
        """Cancel pressed: the job stops at its next check and its best result so far is shown."""
        with self._lock:
            if not self.busy:
                return
            self._user_cancelled = True
            self._cancel.set()
        self.label.value = "Cancelling…"

    def start(self, fn: Callable, on_done: Callable, label: str) -> threading.Thread:
        with self._lock:
            replaced = self.busy
            if replaced:
                self._cancel.set()   # the old job stops at its next check; its result is dropped
                self.superseded += 1
            self._generation += 1
            generation = self._generation
            self._cancel = cancel = threading.Event()
            self._user_cancelled = False
        self.bar.value = 0
        self.widget.layout.display = "flex"
        self.cancel_button.disabled = False
        self.label.value = f"{label}…" + (" (the previous run was cancelled)" if replaced else "")
        t0 = time.perf_counter()

        def current() -> bool:
            return generation == self._generation

        def progress(fraction: float, message: str = "") -> None:
            if not current():
                return
            self.bar.value = int(1000 * min(max(float(fraction), 0.0), 1.0))
            if message:
                self.label.value = str(message)

        def work():
            try:
                result = fn(progress, cancel)
            except Exception as exc:
                with self._lock:
                    if not current():
                        return
                    log.exception("%s failed", label)
                    self.report_error(f"{label} failed: {plain_message(exc)}")
                    self._idle()
                return
            with self._lock:  # a newer start waits until this result is in (or dropped)
                if not current():
                    log.info("%s: result of a replaced run discarded", label)
                    return
                user_cancelled = self._user_cancelled
                before = self.messages_during_done
                try:
                    outcome = on_done(result)
                except Exception as exc:
                    log.exception("%s result failed", label)
                    self.report_error(f"{label} failed: {plain_message(exc)}")
                    if current():
                        self._idle()
                    return
                if not current():  # on_done started a follow-up job: it reports for itself
                    return
                if outcome is DROPPED:
                    self._idle()
                    return
                said = self.messages_during_done != before
                seconds = time.perf_counter() - t0
                why = stop_reason(result)
                if user_cancelled:
                    self.report(f"{label} stopped after {seconds:.1f} s because Cancel was pressed; "
                                "the best result so far is shown" + (f" ({why})" if why else ""))
                elif not said:
                    self.report(f"{label} finished in {seconds:.2f} s" + (f"; it stopped early: {why}" if why else ""))
                self._idle()
            if self.on_finished is not None:
                try:
                    self.on_finished()
                except Exception:
                    log.exception("after %s", label)

        thread = threading.Thread(target=work, name=f"archistat-{label}", daemon=True)
        self._thread = thread
        thread.start()
        return thread

    def drop(self) -> None:
        """The running job belongs to a state that is gone: stop it at its next check, drop its
        result without a word and hide the progress row."""
        with self._lock:
            if not self.busy:
                return
            self._cancel.set()
            self._generation += 1
            self._idle()

    def _idle(self) -> None:
        self.widget.layout.display = "none"
        self.cancel_button.disabled = True
        self.label.value = ""

    def wait(self, timeout_s: float = 60.0) -> None:
        """Block until the current job ends (tests and scripts); a replacing job is waited for too."""
        deadline = time.monotonic() + timeout_s
        while True:
            thread = self._thread
            if thread is None:
                return
            thread.join(max(0.0, deadline - time.monotonic()))
            if thread is self._thread or time.monotonic() >= deadline:
                return


#: What ``on_done`` returns for a result it dropped (its job was superseded): the runner then
#: says nothing ("finished in" would speak of a result nobody sees).
DROPPED = object()


class _Failed:
    """What a background job returns instead of raising, so the page can clear its busy state first."""

    def __init__(self, exc: BaseException):
        self.exc = exc


def run_job(page: "Page", work, done, label: str, is_current: Callable[[], bool], clear_busy: Callable[[], None]):
    """``page.run_in_background`` with the page's own bookkeeping: a result for a superseded request
    is dropped; a failure clears the page's busy state, then reaches the shell's error message."""
    def safe(progress, cancel):
        try:
            return work(progress, cancel)
        except Exception as exc:   # re-raised in finish, after the page is consistent again
            log.exception("%s failed", label)
            return _Failed(exc)

    def finish(out):
        if not is_current():
            return DROPPED
        if isinstance(out, _Failed):
            clear_busy()
            raise out.exc
        done(out)
    page.run_in_background(safe, finish, label)


class Page(BuiltOnUse):
    """A tab of the app. Subclasses set ``title``, ``document_types``, ``project_keys`` and ``widget``;
    a tab with one state passes it to ``__init__`` and implements ``render(state)``.

    The defaults below let a page that implements only ``set_document``/``document`` take part
    in the project file: its part is its document under the key of its type.
    """

    title = "Page"
    document_types: tuple[str, ...] = ()
    project_keys: tuple[str, ...] = ()

    #: Undo steps a page keeps (each a whole past state).
    history_length = 50

    def __init__(self, app, state=None):
        self.app = app
        self.keeps_state = state is not None   # commit, undo and redo work on self.state
        if state is not None:
            self.state = state
            self.history: list = []     # past states, oldest first (Undo pops the last)
            self.future: list = []      # states undone, for Redo
        self._render_depth = 0
        self._told_views: Optional[dict] = None   # the view settings the shell last heard of
        self._job_token = 0

    _BUILT_ON_USE = {"widget": "_build_widget"}

    def _build_widget(self) -> None:
        """An empty box, for a page that sets no widget of its own (every tab sets one)."""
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

    def exports(self) -> list[tuple[str, str, str, Callable[[], bytes]]]:
        """Extra Export entries: ``(label, filename, mime, make_bytes)``."""
        return []

    def keys(self) -> tuple[str, ...]:
        """The project keys this page owns: its ``project_keys`` (every tab declares them)."""
        return tuple(self.project_keys)

    def project_parts(self) -> dict:
        """This page's part of the project: its document under its project key."""
        from lib.model import IrregularDocument, Program, document_type
        doc = self.document()
        if doc is None:
            return {}
        keys = self.keys()
        kind = document_type(doc)
        if kind in keys:
            return {kind: doc}
        if "irregular" in keys and isinstance(doc, Program):
            return {"irregular": IrregularDocument(doc)}
        return {}

    def set_project_parts(self, parts: dict) -> None:
        """Restore from project parts (keys this page does not own, or missing, change nothing)."""
        from lib.model import IrregularDocument, document_type
        for key in self.keys():
            doc = parts.get(key)
            if doc is None:
                continue
            if document_type(doc) in self.document_types:
                self.set_document(doc)
            elif isinstance(doc, IrregularDocument) and "program" in self.document_types:
                self.set_document(doc.program)

    def on_show(self) -> None:
        """The tab became the active one (a page may refresh what it shows)."""

    #: What the user calls this tab's document in a message ("Ctrl+Z brings back your plan");
    #: None: the shell's table (plan, program, assembly, work).
    document_noun: Optional[str] = None

    def can_undo(self) -> bool:
        """Whether Undo has a step to go back to (the page's ``history`` of past states).

        The shell says "Ctrl+Z brings back your plan" after Open, Examples, New or Send only when
        this is true, so the message never promises what Undo cannot do.
        """
        return bool(getattr(self, "history", None))

    def teach_document(self, kind: str):
        """The document of type ``kind`` (``building``, ``layout``, ``assembly``, ``irregular``) this
        tab holds, for an exercise's check; None if it holds none.

        The default takes it from ``project_parts()`` (Precast's layout, Irregular's whole
        document), else ``document()`` when that is of the type.
        """
        from lib.model import document_type
        doc = self.project_parts().get(kind)
        if doc is None:
            d = self.document()
            if d is not None and document_type(d) == kind:
                doc = d
        return doc

    def refuse_edit(self, previous) -> None:
        """Put back ``previous``, the document before an edit that must not stand (an exercise's
        locked part changed).

        The default undoes the edit (the consistency check may have added a second step, so up
        to three steps, while the document differs from ``previous``), and opens ``previous`` if
        undoing does not get there. A page whose edits are not undo steps overrides it.
        """
        for _ in range(3):
            if self._same(previous) or not self.can_undo():
                break
            self.undo()
        if not self._same(previous):
            self.set_document(previous)

    def _same(self, doc) -> bool:
        from lib.model import document_type
        try:
            return self.teach_document(document_type(doc)) == doc
        except Exception:
            return False

    # -- the one state: commit, render, bind, undo ------------------------------------------------
    def commit(self, edit, message: Optional[str] = None, level: str = "info", undoable: bool = True,
               changed: bool = True, undo_to=None) -> None:
        """The one way the page's state changes: ``edit`` is a new state, or a function of the
        current state that returns the new one (it may raise: nothing changes then).

        The old state becomes an undo step when ``undoable`` and ``is_undo_step(old, new)`` (the
        list keeps ``history_length`` steps and a new step clears Redo); ``render(new)`` runs once;
        ``message`` is said at ``level`` (``"info"``, ``"error"``); and the shell hears of the
        change (autosave) when ``changed`` and ``is_document_change(old, new)``. ``undo_to`` is
        the step Undo goes back to when it is not the state just before (a setting committed
        first, then the result it asked for). When ``view_settings()`` differ afterwards, the
        shell keeps them with the work (``view_changed``), so a reload shows them again.
        """
        old = self.state
        new = edit(old) if callable(edit) else edit
        views_before = self._told_views if self._told_views is not None else self.view_settings()
        if undo_to is not None or (undoable and self.is_undo_step(old, new)):
            self.history = (self.history + [old if undo_to is None else undo_to])[-self.history_length:]
            self.future = []
        if message is not None:
            new = self.noted(new, level, message)
        self.state = new
        self.show(new)
        if message:
            (self.error if level == "error" else self.status)(message)
        if changed and self.is_document_change(old, new):
            self.changed()
        self._told_views = self.view_settings()
        if self._told_views != views_before:   # a setting a reload brings back: kept with the work
            self.view_changed()

    def render(self, state) -> None:
        """Set every widget from ``state`` (a subclass draws its tab here; the base has none)."""

    def show(self, state=None) -> None:
        """Render ``state`` (the current one by default) with the widgets' observers held off, so
        render's assignments to bound widgets are not read back as edits. ``commit`` calls it; a
        page calls it itself only to draw what it holds again (a widget put back after a refusal)."""
        self._render_depth += 1
        try:
            self.render(self.state if state is None else state)
        finally:
            self._render_depth -= 1

    @property
    def rendering(self) -> bool:
        """True while ``render`` runs: a bound widget's change then comes from the state."""
        return self._render_depth > 0

    def bind(self, widget, edit: Callable, action: str = "Edit", names: str = "value") -> None:
        """A widget's change of ``names`` becomes ``edit(new_value)``, guarded like any callback.

        Render's own assignments are ignored (no loop back), and a refused edit draws the state
        again, so the widget shows the value the state holds and not the one refused.
        """
        def on_change(change):
            if self.rendering:
                return
            failed = []
            self.guard(action, on_error=lambda: failed.append(True))(edit)(change["new"])
            if failed:
                self.show()
        widget.observe(on_change, names=names)

    def make_undo_buttons(self, undo_tip: str = "Undo the last change (Ctrl+Z)",
                          redo_tip: str = "Redo the change undone (Ctrl+Y)") -> None:
        """``undo_button`` and ``redo_button`` in view, guarded, disabled until a step exists (a
        tab's render sets ``disabled`` from ``history`` and ``future``)."""
        self.undo_button = W.Button(description="Undo", disabled=True, tooltip=undo_tip, layout=W.Layout(width="auto"))
        self.undo_button.on_click(self.guard("Undo")(lambda _b: self.undo()))
        self.redo_button = W.Button(description="Redo", disabled=True, tooltip=redo_tip, layout=W.Layout(width="auto"))
        self.redo_button.on_click(self.guard("Redo")(lambda _b: self.redo()))

    def is_undo_step(self, old, new) -> bool:
        """Whether going from ``old`` to ``new`` is worth an Undo (a page may narrow this to its documents)."""
        return new is not old

    def is_document_change(self, old, new) -> bool:
        """Whether the shell must autosave after ``old`` became ``new`` (default: any change)."""
        return new is not old

    def noted(self, state, level: str, message: str):
        """``state`` with the message said about it (a page whose state keeps its message sets it here)."""
        return state

    def restored(self, past, current):
        """The state Undo or Redo brings back: ``past``, with what the page keeps of ``current``
        (its view, say); the default brings back ``past`` whole."""
        return past

    def undo(self) -> None:
        """Go back one step of ``history``."""
        if not getattr(self, "history", None):
            raise ValueError("nothing to undo")
        self.drop_jobs()
        past = self.history.pop()
        self.future.append(self.state)
        self.commit(self.restored(past, self.state), "Undone", undoable=False)

    def redo(self) -> None:
        """Go forward one step undone."""
        if not self.future:
            raise ValueError("nothing to redo")
        self.drop_jobs()
        nxt = self.future.pop()
        self.history.append(self.state)
        self.commit(self.restored(nxt, self.state), "Redone", undoable=False)

    # -- jobs ---------------------------------------------------------------------------------
    def start_job(self, work: Callable, done: Callable, label: str,
                  on_failure: Optional[Callable[[], None]] = None) -> int:
        """Run ``work(progress, cancel)`` on the page's ``BackgroundRunner`` and ``done(result)`` after.

        Each job gets a token; a newer ``start_job``, an Undo, a Redo or ``drop_jobs()`` makes an
        older token stale, and a stale job's result is dropped (the runner also cancels the job
        it replaces). A failure runs ``on_failure()`` (the page clears its busy state), then
        reaches the tab's message. Returns the job's token.
        """
        self._job_token += 1
        token = self._job_token
        run_job(self, work, done, label, lambda: token == self._job_token, on_failure or (lambda: None))
        return token

    def drop_jobs(self) -> None:
        """Whatever still runs belongs to a state that is gone: it is cancelled and its result
        dropped without a word."""
        self._job_token += 1
        runner_for = getattr(self.app, "runner_for", None)
        if runner_for is not None:
            runner_for(self).drop()

    @property
    def runner(self) -> "BackgroundRunner":
        """This page's worker (progress bar, Cancel), as the shell gives it."""
        return self.app.runner_for(self)

    # -- messages and the shell ---------------------------------------------------------------
    def status(self, message: str) -> None:
        """A success or info message for this tab; it replaces the tab's previous message."""
        self.app.status(message, page=self)

    def error(self, message: str) -> None:
        """An error for this tab, in plain words: what happened and what was kept."""
        self.app.error(message, page=self)

    def changed(self) -> None:
        """The page's document or result changed: the shell refreshes Save and autosaves."""
        self.app.document_changed(self)

    def view_changed(self) -> None:
        """The page's view settings changed (zoom, pan): the shell keeps them with the work."""
        self.app.view_changed(self)

    def view_settings(self) -> dict:
        """What a reload shows again besides the documents (zoom, pan), as plain JSON data."""
        return {}

    def set_view_settings(self, settings: dict) -> None:
        """Show again what ``view_settings`` gave (untrusted: it comes back from the browser)."""

    def guard(self, action: str, on_error: Optional[Callable[[], None]] = None):
        """Decorator: a callback's exception becomes ``"<action> failed: <why>"`` in this tab's
        message, and the state stays as it was (``on_error()`` runs after the message)."""
        if on_error is None:
            return guard(self.error, action)

        def report(text: str) -> None:
            self.error(text)
            on_error()
        return guard(report, action)

    def run_in_background(self, fn: Callable, on_done: Callable, label: str) -> None:
        """``fn(progress, cancel)`` in this page's worker; a newer request cancels a running one
        (``start_job`` adds the page's tokens to this)."""
        self.app.run_in_background(fn, on_done, label, page=self)


class FakeApp:
    """Stands in for the shell in page tests: records messages per page and sent documents.

    ``messages`` is every ``(level, message)`` in order (``"info"``, ``"error"``, ``"changed"``);
    ``by_page[title]`` the same for one page; each page gets its own ``BackgroundRunner``.
    """

    def __init__(self):
        self.messages: list[tuple[str, str]] = []
        self.by_page: dict[str, list[tuple[str, str]]] = {}
        self.sent: list = []
        self.views: dict[str, dict] = {}   # each page's view settings, as the shell keeps them
        self.runners: dict[int, BackgroundRunner] = {}
        self.runner = self._runner(None)

    def _record(self, level: str, message: str, page) -> None:
        self.messages.append((level, message))
        self.by_page.setdefault(getattr(page, "title", ""), []).append((level, message))
        runner = self.runners.get(id(page))
        if runner is not None:
            runner.messages_during_done += 1

    def _runner(self, page) -> BackgroundRunner:
        key = id(page)
        if key not in self.runners:
            self.runners[key] = BackgroundRunner(lambda m: self.error(m, page=page), lambda m: self.status(m, page=page))
        return self.runners[key]

    def status(self, message: str, page=None) -> None:
        self._record("info", message, page)

    def error(self, message: str, page=None) -> None:
        self._record("error", message, page)

    def document_changed(self, page) -> None:
        self._record("changed", page.title, page)

    def view_changed(self, page) -> None:
        self.views[page.title] = page.view_settings()

    def send(self, doc) -> None:
        self.sent.append(doc)

    def runner_for(self, page) -> BackgroundRunner:
        """The page's own runner, as ``App.runner_for`` gives it."""
        return self._runner(page)

    def run_in_background(self, fn, on_done, label, page=None) -> None:
        self._runner(page).start(fn, on_done, label)

    def wait(self, timeout_s: float = 60.0) -> None:
        for runner in list(self.runners.values()):
            runner.wait(timeout_s)

    def page_messages(self, page) -> list[tuple[str, str]]:
        return self.by_page.get(getattr(page, "title", ""), [])

    @property
    def last(self) -> str:
        return self.messages[-1][1] if self.messages else ""

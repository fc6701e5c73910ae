"""The Archistat app shell: header (New, Open, Save, Examples, Export), the tab's message, tool tabs.

Each tool contributes a ``Page`` (``lib.widgets.page``); a tool's tab appears once its module
exists, and is built when it is first shown, so a visitor who only looks at Structure never
imports OpenCV, CVXPY or the other solvers (a class of twenty shares two cores; issue 11).

Documents: Save downloads the project (every built tab's ``project_parts()`` in one file);
Open and Examples read a project or any single document and route it: a project's parts go
to the tabs that own their keys, a single document to the active tab if it takes that type,
else to the first tab that does. A refused file leaves every tab as it was and says why, in
plain words, in the message line under the header. Every change is also kept in the
browser's local storage (``lib.widgets.storage``) and offered back after a reload or a lost
kernel.

Messages belong to the tab they came from and are shown only while it is active; a tab's
next message replaces its last one. The line sits right under the header, in view at
1280 × 800 without scrolling, and has one height: a long message shows its first line and
opens over the page while pointed at or focused, so no message moves the canvas under the
pointer. Beside it, the browser's Restore offer (``lib.widgets.storage``) covers no control.

The Examples menu shows what the active tab shows (an example, "… (edited)" once an edit makes
it differ, or nothing for a file) and lists the exercises (``lib.widgets.exercise_panel``):
opening one shows the exercise panel, which checks every change of that tab's document. A
document that replaces another (Open, Examples, New, Send, Restore) says "Ctrl+Z brings back
your plan" when the tab's Undo holds the one replaced.
"""
from __future__ import annotations

import base64
import contextlib
import html
import importlib
import json
import importlib.util
import logging
import os
import pathlib
import re
import time
import uuid
from dataclasses import dataclass
from typing import Callable, Optional

import ipywidgets as W

from lib.model import DocumentError, Exercise, Project, Submission, document_type, load_document, parse_json
from lib.widgets.page import BackgroundRunner, Page, guard, plain_message, take_upload
from lib.widgets.storage import ProjectStorage

log = logging.getLogger("archistat")

ROOT = pathlib.Path(__file__).resolve().parents[2]
MAX_UPLOAD_BYTES = 8 * 1024 * 1024
#: Export entries made at once as links; any other is made when its button is clicked.
CHEAP_EXPORTS = ("PNG", "SVG", "Document (JSON)")
#: How long a note() waits for the tab's next message of the same callback.
NOTE_S = 0.5
#: The Examples menu's entry for "the example shown, since edited" (choosing it changes nothing).
EDITED = ("edited", "")


@dataclass(frozen=True)
class Tool:
    """A tab of the shell, described without importing its module (tabs are built on first show).

    ``types`` are the document types the tab opens and ``keys`` its project keys, used until
    the page exists (then its own ``document_types`` and ``project_keys`` decide); ``examples``
    is a glob under ``examples/`` listed in the Examples menu before the tab is built.
    """

    title: str
    module: str
    cls: str
    types: tuple[str, ...]
    keys: tuple[str, ...]
    examples: str
    noun: str = "work"       # what a message calls the tab's document ("Ctrl+Z brings back your plan")
    teach: str = ""          # the exercises' name of the tool (lib.teach: structure, precast, …)


TOOLS = (Tool("Structure", "lib.widgets.structural_page", "StructurePage", ("building",), ("building",),
              "buildings/*.json", "plan", "structure"),
         Tool("Precast", "lib.widgets.precast_page", "PrecastPage", ("program", "layout"), ("program", "layout"),
              "programs/*.json", "program", "precast"),
         Tool("Masonry", "lib.widgets.masonry_page", "MasonryPage", ("assembly",), ("assembly",), "assemblies/*.json",
              "assembly", "masonry"),
         Tool("Irregular", "lib.widgets.irregular_page", "IrregularPage", ("irregular", "components", "program"),
              ("irregular",), "irregular/*_program_*.json", "work", "irregular"))
PLAN_ONLY = Tool("Plan", "lib.widgets.plan_page", "PlanPage", ("building",), ("building",), "buildings/*.json",
                 "plan", "structure")

CSS = """<style>
/* The message line has one fixed height, so no message moves what is under it (the canvas
   stayed put at y = 196 px only under one-line messages). A longer message shows its first line
   with an ellipsis and opens over the page, not into it, while pointed at or focused. */
.archistat-message-box {position: relative; height: 30px; min-width: 0; overflow: visible}
.archistat-message-box > .widget-html, .archistat-message-box .widget-html-content {position: static;
  width: 100%; height: 30px; margin: 0; overflow: visible}
.archistat-status {position: absolute; left: 0; top: 0; max-width: 100%; box-sizing: border-box; height: 30px;
  font: 14px sans-serif; padding: 5px 10px; border-radius: 3px; background: #eef3fa; line-height: 20px;
  color: #1b1f24; white-space: nowrap; overflow: hidden; text-overflow: ellipsis; outline: none}
.archistat-status:hover, .archistat-status:focus {height: auto; white-space: normal; overflow-wrap: anywhere;
  z-index: 60; box-shadow: 0 3px 10px rgba(0,0,0,.18)}
.archistat-status.error {background: #fdecec; color: #a4161a; border-left: 4px solid #a4161a}
.archistat-status.empty {background: transparent; box-shadow: none}
.archistat-banner-slot {flex: 0 0 auto; display: flex; align-items: center; overflow: visible}
/* the header is as tall as with Export's links in it, so showing them moves nothing below */
.archistat-header {min-height: 34px}
.archistat-link {display: inline-block; padding: 4px 12px; margin: 0 2px; border: 1px solid #c5cbd6;
  background: #f5f7fa; color: #1b1f24 !important; text-decoration: none; font: 13px sans-serif; border-radius: 2px;
  line-height: 20px; cursor: pointer}
.archistat-link:hover {background: #e9edf3}
.archistat-title {font: 600 17px sans-serif; padding: 4px 12px 0 0}
.archistat-open {font-size: 0 !important}
.archistat-open i, .archistat-open .fa {display: none !important}
.archistat-open::after {content: "Open"; font-size: var(--jp-widgets-font-size, 13px)}
/* the same for the Irregular tab's image upload: its label without the upload counter "(0)" */
.archistat-upload-image {font-size: 0 !important}
.archistat-upload-image i, .archistat-upload-image .fa {display: none !important}
.archistat-upload-image::after {content: "Upload image"; font-size: var(--jp-widgets-font-size, 13px)}
.archistat-message-row {position: sticky; top: 0; z-index: 20; background: var(--jp-layout-color0, white);
  height: 32px; overflow: visible}
/* sticky needs every box between the message row and the page's scroller to let it overflow */
.archistat-app, .jp-OutputArea:has(.archistat-app), .jp-OutputArea-child:has(.archistat-app),
.jp-OutputArea-output:has(.archistat-app) {overflow: visible !important}
</style>"""

#: Singular nouns for the lists of a document, to say where a problem is without a field path.
NOUNS = {"levels": "level", "rooms": "room", "stairs": "stair", "voids": "void", "openings": "opening",
         "projections": "projection", "columns": "column", "beams": "beam", "blocks": "block", "cables": "cable",
         "components": "wall component", "adjacency": "connection", "parts": "part", "panels_m": "panel width"}


def _module_exists(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


def download_link(label: str, filename: str, mime: str, data: bytes, css_id: str = "") -> str:
    """An anchor that downloads ``data`` when clicked (a data: URL; nothing is fetched)."""
    b64 = base64.b64encode(data).decode("ascii")
    ident = f' id="{css_id}"' if css_id else ""
    return (f'<a class="archistat-link"{ident} download="{html.escape(filename)}" '
            f'href="data:{mime};base64,{b64}">{html.escape(label)}</a>')


def _slug(text: str, default: str) -> str:
    s = re.sub(r"[^A-Za-z0-9]+", "_", text or "").strip("_").lower()
    return s or default


def describe_place(path: str, data) -> str:
    """Where a field path points, in words: ``levels[0].rooms[3].rect`` → ``level L0, room R4, rect``.

    Items of a list are named by their ``id`` or ``name`` when the file gives one, else counted
    from 1, so a person can find the place in the plan rather than in the JSON.
    """
    words: list[str] = []
    node = data
    list_key = ""
    for token in re.findall(r"[^.\[\]]+|\[\d+\]", path or ""):
        if token.startswith("["):
            i = int(token[1:-1])
            item = node[i] if isinstance(node, list) and 0 <= i < len(node) else None
            label = ""
            if isinstance(item, dict):
                label = next((str(item[k]) for k in ("id", "name") if isinstance(item.get(k), str) and item[k]), "")
            noun = NOUNS.get(list_key, "item")
            if words and words[-1] == list_key:
                words.pop()
            words.append(f"{noun} {label}" if label else f"{noun} {i + 1}")
            node = item
        else:
            node = node.get(token) if isinstance(node, dict) else None
            list_key = token
            words.append(token.replace("_", " "))
    return ", ".join(words)


#: What each project part is called in a message.
PART_NOUNS = {"building": "plan", "program": "program", "layout": "layout", "assembly": "assembly",
              "irregular": "irregular plan"}


def saved_message(content: dict) -> str:
    """What Save wrote, from the browser's ``saved`` message (untrusted: names are checked).

    >>> saved_message({"filename": "archistat_project.archistat.json", "parts": ["building", "assembly"]})
    'Saved archistat_project.archistat.json (plan, assembly): Open reads it back'
    """
    name = content.get("filename")
    name = name[:80] if isinstance(name, str) and name else "the project"
    parts = content.get("parts")
    nouns = [PART_NOUNS[p] for p in PART_NOUNS if isinstance(parts, list) and p in parts]
    return f"Saved {name}" + (f" ({', '.join(nouns)})" if nouns else " (empty)") + ": Open reads it back"


def plain_document_error(exc: DocumentError, raw: bytes | str | None) -> str:
    """A DocumentError in words, its place named by ids rather than by a path."""
    if not exc.path:
        return exc.message
    try:
        data = parse_json(raw) if raw is not None else None
    except DocumentError:
        # a file the reader refuses (a NaN, say) may still be JSON to Python, which names its places
        try:
            data = json.loads(raw)
        except (TypeError, ValueError):
            data = None
    return f"{describe_place(exc.path, data)}: {exc.message}"


class App:
    """Build the app; ``App().widget`` is what ``app.ipynb`` displays.

    Parameters
    ----------
    build_all : bool
        Build every tab at once (scripts and tests); by default a tab is built when first shown.
    defer_start : bool
        Leave out what depends on the process that will show the app: its environment (a hub
        user's exercise menu and class gallery) and threads (the hub's admin question). For an
        app built before its kernel exists (:func:`prebuild`); :meth:`ready` then calls
        :meth:`start` in the kernel.
    """

    def __init__(self, build_all: bool = False, defer_start: bool = False):
        t0 = time.perf_counter()
        self.tools = [t for t in TOOLS if _module_exists(t.module)]
        if not self.tools or self.tools[0].title != "Structure":
            self.tools.insert(0, PLAN_ONLY)
        n = len(self.tools)
        self._pages: list[Optional[Page]] = [None] * n
        self.slots = [W.VBox() for _ in range(n)]
        self.runners: list[BackgroundRunner] = [self._make_runner(i) for i in range(n)]
        self.messages: list[tuple[str, str]] = [("info", "")] * n
        self._resetting = False
        self._menu: list = []                            # the Examples menu's entries, without "(edited)"
        self._shown: list = [None] * n                   # the menu entry each tab shows, if any
        self._shown_doc: list = [None] * n               # that entry's document as opened
        self._edited: list[bool] = [False] * n           # an edit made the tab differ from it
        self.teach = None                                # the exercise panel, built on first use
        self.replacing: set[int] = set()                 # tabs whose document is being replaced
        self._notes: dict[int, tuple[str, float]] = {}   # note() texts waiting for a tab's next message
        self._building: Optional[int] = None
        self._started = False
        self.build_seconds: dict[str, float] = {}

        self.message_line = W.HTML("")
        self.progress_slot = W.Box(layout=W.Layout(align_items="center"))
        self.storage = ProjectStorage(on_restore=self.restore_text)
        self.storage.on_msg(self._storage_message)

        self.new_button = W.Button(description="New", tooltip="Start a new document in this tab",
                                   layout=W.Layout(width="auto"))
        self.new_button.on_click(guard(self.error, "New")(lambda _b: self.new()))
        self.upload = W.FileUpload(accept=".json,application/json", multiple=False, description="Open",
                                   tooltip="Open a project or a document of any tab (JSON)",
                                   layout=W.Layout(width="auto"))
        self.upload.add_class("archistat-open")
        self.upload.observe(guard(self.error, "Open")(self._uploaded), names="value")
        self.examples = W.Dropdown(options=[], value=None, description="Examples",
                                   layout=W.Layout(width="300px"), style={"description_width": "64px"})
        self.examples.observe(guard(self.error, "Open example")(self._example_chosen), names="value")
        self.export_button = W.Button(description="Export", tooltip="Pictures and files of this tab for other programs",
                                      layout=W.Layout(width="auto"))
        self.export_button.on_click(guard(self.error, "Export")(lambda _b: self.export()))
        self.export_links = W.HTML("")
        self.export_buttons = W.HBox()
        header = W.HBox([W.HTML(CSS + '<span class="archistat-title">Archistat</span>'), self.new_button, self.upload,
                         self.storage, self.examples, self.export_button, self.export_links,
                         self.export_buttons],
                        layout=W.Layout(align_items="center", flex_flow="row wrap"))
        header.add_class("archistat-header")
        message_box = W.Box([self.message_line], layout=W.Layout(flex="1 1 auto"))
        message_box.add_class("archistat-message-box")
        # where the storage widget puts its Restore offer: in the message row, beside the message,
        # so it covers no control (it used to float over Examples and Export)
        self.banner_slot = W.Box()
        self.banner_slot.add_class("archistat-banner-slot")
        message_row = W.HBox([message_box, self.banner_slot, self.progress_slot],
                             layout=W.Layout(align_items="center", margin="2px 0 4px 0"))
        message_row.add_class("archistat-message-row")

        self.tabs = W.Tab(children=self.slots)
        for i, tool in enumerate(self.tools):
            self.tabs.set_title(i, tool.title)
        self.widget = W.VBox([header, message_row, self.tabs])
        self.widget.add_class("archistat-app")

        self._build(0)
        if build_all:
            for i in range(1, n):
                self._build(i)
        self.tabs.observe(guard(self.error, "Showing the tab")(self._tab_changed), names="selected_index")
        self._refresh_examples()
        if not defer_start:
            self.start()
        first = self.page(0).document()
        if not self.messages[0][1] and first is not None:
            self.status(f"Showing the example {getattr(first, 'name', '') or 'plan'}: edit it, open a file "
                        "or choose an example", index=0)
        self._show_message()
        self._started = True
        self.build_seconds["app"] = time.perf_counter() - t0

    def start(self) -> None:
        """What the app does in the process that shows it: ask the hub whether this user is an
        admin (in a thread, so the first page does not wait), whose menu gains the class gallery."""
        if any(t.teach for t in self.tools):
            from lib.widgets.exercise_panel import ask_hub_then
            ask_hub_then(self._refresh_examples)

    @classmethod
    def ready(cls) -> "App":
        """The app for this kernel: ``app.ipynb`` calls it.

        In a kernel forked from the warm process of ``lib.serving.KernelFactory`` (``make run``),
        the app that process built before it forked (:func:`prebuild`), started here; anywhere
        else, and for every later call, a new ``App()``. Both are the same app: the forked one
        was built by the same code from the same files, and its widgets' comms are registered
        with this kernel's comm manager (the page asks the kernel for every widget's state when
        it connects, so the opening messages that were never sent are not missed).
        """
        global _PREBUILT
        app, _PREBUILT = _PREBUILT, None
        if app is None or not _in_a_forked_kernel():
            return cls()
        _bind_comms_to_this_kernel()
        # what must differ between pages: the browser tells its own copy of the work from an
        # earlier visit's by this (each fork would otherwise carry the prebuilt app's)
        app.storage.session = uuid.uuid4().hex
        if app._menu != app._tab_options() + app._exercise_options():   # this user's exercise menu
            app._refresh_examples()
        app.start()
        return app

    # ---- tabs ------------------------------------------------------------------------------------
    @property
    def pages(self) -> list[Page]:
        """The tabs built so far, in tab order."""
        return [p for p in self._pages if p is not None]

    def page(self, i: int) -> Page:
        """Tab ``i``'s page, built now if it was not yet shown."""
        return self._build(i)

    def is_built(self, i: int) -> bool:
        return self._pages[i] is not None

    def _build(self, i: int) -> Page:
        if self._pages[i] is not None:
            return self._pages[i]
        tool = self.tools[i]
        t0 = time.perf_counter()
        if self._started:    # a tab opened later says so while it builds; the first is built before display
            self.slots[i].children = (W.HTML(f'<div style="padding: 24px; font: 15px sans-serif">Opening the '
                                             f'{html.escape(tool.title)} tab…</div>'),)
        self._building = i   # a page that reports or starts work from its constructor is this tab
        try:
            page = self._construct(i, tool)
        finally:
            self._building = None
        self._pages[i] = page
        self.slots[i].children = (page.widget,)
        self._initial_example(i)
        self._autosave(page, edited=False)   # Save holds every built tab's work, edited or not
        self.build_seconds[tool.title] = time.perf_counter() - t0
        if i > 0 and not self.messages[i][1]:
            doc = page.document()
            name = getattr(doc, "name", "") if doc is not None else ""
            if name:
                self.status(f"Showing the example {name}: edit it, open a file or choose an example", index=i)
        return page

    def _construct(self, i: int, tool: Tool) -> Page:
        """Every tab is made the same way, ``cls(app)``: a page builds what it needs itself."""
        module = importlib.import_module(tool.module)
        return getattr(module, tool.cls)(self)

    @property
    def editor(self):
        """The plan editor of the first tab (Structure or Plan), for scripts and tests."""
        page = self._pages[0]
        return getattr(page, "editor", None) if page is not None else None

    def _tab_changed(self, change) -> None:
        i = change["new"] or 0
        if self._pages[i] is None:
            try:
                self._build(i)
            except Exception as exc:
                log.exception("tab %s failed to start", self.tools[i].title)
                self.slots[i].children = (W.HTML(f'<div class="archistat-status error">The {self.tools[i].title} '
                                                 f'tab could not start: {html.escape(plain_message(exc))}</div>'),)
                return
            self._refresh_examples()
        self._clear_export()
        self._show_message()
        self._sync_examples()
        if self.teach is not None:
            self.teach.render()     # its card shows over its own tab only
        try:
            self._pages[i].on_show()
        except Exception as exc:
            log.exception("on_show failed")
            self.error(f"Showing the tab failed: {plain_message(exc)}", index=i)

    @property
    def active_index(self) -> int:
        return self.tabs.selected_index or 0

    @property
    def active(self) -> Page:
        return self.page(self.active_index)

    def index_of(self, page) -> int:
        for i, p in enumerate(self._pages):
            if p is page:
                return i
        raise ValueError("not a tab of this app")

    def _select(self, i: int) -> None:
        if self.tabs.selected_index != i:
            self.tabs.selected_index = i

    # ---- messages: one per tab, shown while the tab is active ---------------------------------------
    def _index(self, page=None, index: Optional[int] = None) -> int:
        if index is not None:
            return index
        if page is not None:
            try:
                return self.index_of(page)
            except ValueError:
                if self._building is not None:
                    return self._building
        return self.active_index

    def note(self, message: str, index: int) -> None:
        """Say ``message`` in tab ``index`` now, and add it to the tab's next message if that comes
        within the same callback (a page that reports after notifying the shell, as Undo does,
        would otherwise replace it at once)."""
        self.status(message, index=index)
        self._notes[index] = (message, time.monotonic() + NOTE_S)

    def _say(self, level: str, message: str, page=None, index: Optional[int] = None) -> None:
        i = self._index(page, index)
        pending = self._notes.pop(i, None)
        if pending is not None and time.monotonic() < pending[1] and pending[0] != message:
            message = f"{message}; {pending[0][:1].lower()}{pending[0][1:]}"
        self.messages[i] = (level, str(message))
        self.runners[i].messages_during_done += 1
        if i == self.active_index:
            self._show_message()

    def status(self, message: str, page=None, index: Optional[int] = None) -> None:
        """A success or info message for a tab (the active one by default); it replaces the tab's last."""
        self._say("info", message, page, index)

    def error(self, message: str, page=None, index: Optional[int] = None) -> None:
        """An error for a tab (the active one by default), shown in red until the tab's next message."""
        log.warning("%s", message)
        self._say("error", message, page, index)

    def message_of(self, i: int) -> tuple[str, str]:
        return self.messages[i]

    def _show_message(self) -> None:
        i = self.active_index
        level, text = self.messages[i]
        cls = "archistat-status" + (" error" if level == "error" else "") + ("" if text else " empty")
        mark = "⚠ " if level == "error" else ""
        # tabindex: the keyboard opens a long message as the pointer does (focus shows it whole)
        self.message_line.value = (f'<div class="{cls}" role="status" aria-live="polite" tabindex="0">'
                                   f'{mark}{html.escape(text)}</div>')
        self.progress_slot.children = (self.runners[i].widget,)

    @property
    def status_text(self) -> str:
        """The message in view (the active tab's), as text."""
        return html.unescape(re.sub(r"<[^>]+>", "", self.message_line.value)).strip()

    # ---- background work: one runner per tab ---------------------------------------------------------
    def _make_runner(self, i: int) -> BackgroundRunner:
        return BackgroundRunner(lambda m: self.error(m, index=i), lambda m: self.status(m, index=i),
                                on_finished=lambda: self._page_changed(i))

    def runner_for(self, page) -> BackgroundRunner:
        return self.runners[self._index(page)]

    def run_in_background(self, fn, on_done, label, page=None) -> None:
        """Run ``fn(progress, cancel)`` on the page's runner; a newer request cancels a running one."""
        self.runner_for(page).start(fn, on_done, label)

    def wait(self, timeout_s: float = 60.0) -> None:
        for r in self.runners:
            r.wait(timeout_s)

    # ---- documents ---------------------------------------------------------------------------------
    def _types_of(self, i: int) -> tuple[str, ...]:
        p = self._pages[i]
        return tuple(p.document_types) if p is not None else self.tools[i].types

    def _keys_of(self, i: int) -> tuple[str, ...]:
        p = self._pages[i]
        return p.keys() if p is not None else self.tools[i].keys

    def index_for(self, doc_type: str) -> int:
        """The tab that opens ``doc_type``: the active one if it can, else the first that can."""
        if doc_type in self._types_of(self.active_index):
            return self.active_index
        for i in range(len(self.tools)):
            if doc_type in self._types_of(i):
                return i
        raise ValueError(f"no tab of this app opens {doc_type} documents")

    def page_for(self, doc_type: str) -> Page:
        return self.page(self.index_for(doc_type))

    def open_document(self, doc, source: str = "") -> Page:
        """Open a document object: a project's parts in their tabs, any other in the tab for its type."""
        if isinstance(doc, Project):
            return self.open_project(doc, source)
        kind = document_type(doc)
        i = self.index_for(kind)
        page = self.page(i)
        before = page.document()
        with self._replacing(i):
            page.set_document(doc)  # raises with a message and changes nothing if refused
        self._select(i)
        note = self._opened(i, None)
        self.status(f"Opened {source or kind}" + (f" in the {page.title} tab" if len(self.tools) > 1 else "")
                    + self.way_back(i, before) + note, index=i)
        self._page_changed(i)
        return page

    def way_back(self, i: int, before) -> str:
        """``"; Ctrl+Z brings back your plan"`` after a document replaced tab ``i``'s ``before``, when
        there is one worth bringing back (not none, not the same, not a blank new one) and the
        tab's Undo holds it; else ""."""
        page = self._pages[i]
        if page is None or before is None:
            return ""
        try:
            if before == page.document() or before == page.new_document() or not page.can_undo():
                return ""
        except Exception:
            log.exception("way_back")
            return ""
        noun = getattr(page, "document_noun", None) or self.tools[i].noun
        return f"; Ctrl+Z brings back your {noun}"

    def open_project(self, project: Project, source: str = "the project") -> Page:
        """Give each tab its parts of the project; if one tab refuses, every tab is put back."""
        parts = project.parts()
        if not parts:
            raise ValueError(f"{source} holds no document")
        targets = [(i, {k: v for k, v in parts.items() if k in self._keys_of(i)}) for i in range(len(self.tools))]
        targets = [(i, sub) for i, sub in targets if sub]
        unused = set(parts) - {k for _, sub in targets for k in sub}
        if not targets:
            raise ValueError(f"no tab of this app opens the parts of {source} ({', '.join(sorted(parts))})")
        done: list[tuple[int, dict]] = []
        documents_before = {}
        for i, sub in targets:
            page = self.page(i)
            before = page.project_parts()
            documents_before[i] = page.document()
            try:
                with self._replacing(i):
                    page.set_project_parts(sub)
            except Exception as exc:
                for j, old in reversed(done):
                    try:
                        with self._replacing(j):
                            self.page(j).set_project_parts(old)
                    except Exception:
                        log.exception("putting back the %s tab failed", self.tools[j].title)
                why = (plain_document_error(exc, None) if isinstance(exc, DocumentError) else plain_message(exc))
                raise ValueError(f"the {self.tools[i].title} tab refused its part ({why}); "
                                 "every tab keeps what it had") from None
            done.append((i, before))
        titles = [self.tools[i].title for i, _ in targets]
        backs = {}
        for i, sub in targets:
            backs[i] = self.way_back(i, documents_before[i]) + self._opened(i, None)
            self.status(f"Opened {', '.join(sorted(sub))} from {source}{backs[i]}", index=i)
            self._page_changed(i)
        active = self.active_index
        if active not in [i for i, _ in targets]:
            self._select(targets[0][0])
        note = f"; {', '.join(sorted(unused))} could not be shown here" if unused else ""
        self.status(f"Opened {source}: {', '.join(titles)}{note}{backs.get(self.active_index, '')}",
                    index=self.active_index)
        return self.page(self.active_index)

    def send(self, doc) -> None:
        """Open a document produced by one tool in the tab that edits its type."""
        self.open_document(doc, f"the {document_type(doc)} from {self.active.title}")

    def open_bytes(self, data: bytes, name: str = "file") -> None:
        """Open a file's bytes: a project or any document; a refusal changes nothing and says why."""
        if len(data) > MAX_UPLOAD_BYTES:
            raise ValueError(f"{name} is {len(data) / 1e6:.1f} MB, over the {MAX_UPLOAD_BYTES // 2**20} MB limit; "
                             "nothing was changed")
        try:
            doc = load_document(data)
        except DocumentError as exc:
            raise ValueError(f"{name} is not a document Archistat can open: {plain_document_error(exc, data)}; "
                             "nothing was changed") from None
        if isinstance(doc, Exercise):          # a teacher's exercise file: opened as an exercise
            self.teach_panel().open_exercise(doc, None, name)
            return
        if isinstance(doc, Submission):        # a student's submission: its document, in its tab
            doc = doc.document
        try:
            self.open_document(doc, name)
        except DocumentError as exc:
            raise ValueError(f"{name} was not opened: {plain_document_error(exc, data)}") from None
        except ValueError as exc:
            raise ValueError(f"{name} was not opened: {plain_message(exc)}") from None

    def _uploaded(self, change) -> None:
        take_upload(self.upload, change, self.open_bytes)

    def restore_text(self, text: str, label: str = "", exercise: str = "", views: str = "") -> None:
        """The browser's copy of an earlier visit, accepted by the user: open it like a file, with
        the tabs' views (zoom, pan) and the exercise that was open then over it (untrusted: read
        as strictly as a file)."""
        try:
            project = load_document(text)
            if not isinstance(project, Project):
                raise ValueError("the browser's copy is not a project")
            when = f" of {label[:40]}" if label else ""
            self.open_project(project, f"the work{when} kept in this browser")
        except Exception as exc:
            log.exception("restore failed")
            why = plain_document_error(exc, text) if isinstance(exc, DocumentError) else plain_message(exc)
            self.error(f"Restore failed: {why}; every tab keeps what it had")
            return
        self._restore_views(views)
        if not exercise:
            return
        try:
            ex = load_document(exercise)
            if not isinstance(ex, Exercise):
                raise ValueError("the browser's copy of the exercise is not an exercise")
            i, note = self.teach_panel().resume(ex)
            self._select(i)
            level, said = self.messages[i]
            self.status(f"{said}; {note}" if said else note[:1].upper() + note[1:], index=i)
        except Exception as exc:
            log.exception("restore failed")
            why = plain_document_error(exc, text) if isinstance(exc, DocumentError) else plain_message(exc)
            self.error(f"The work was restored, but not its exercise: {why}; the Examples menu opens it again")

    def new(self) -> None:
        i = self.active_index
        page = self.page(i)
        doc = page.new_document()
        if doc is None:
            raise ValueError(f"the {page.title} tab has no new document")
        before = page.document()
        with self._replacing(i):
            page.set_document(doc)
        note = self._opened(i, None)
        self.status(f"New {document_type(doc)}{self.way_back(i, before)}{note}", index=i)
        self._page_changed(i)

    # ---- examples --------------------------------------------------------------------------------
    def _tab_examples(self, i: int) -> list[tuple[str, str]]:
        p = self._pages[i]
        if p is not None:
            return list(p.examples())
        return [(f.stem.split("_", 1)[-1].replace("_", " "), str(f))
                for f in sorted((ROOT / "examples").glob(self.tools[i].examples)) if "components" not in f.stem]

    def _tab_options(self) -> list:
        return [(f"{self.tools[i].title}: {label}", (i, path)) for i in range(len(self.tools))
                for label, path in self._tab_examples(i)]

    def _refresh_examples(self) -> None:
        """The Examples menu: every tab's examples (then the exercises, once listed), showing the
        active tab's example while it is unchanged and "… (edited)" once an edit makes it differ."""
        opts = self._tab_options() + self._exercise_options()
        self._menu = opts
        self._sync_examples(force=True)

    def _exercise_options(self) -> list:
        """The menu's "Exercises" group: the shipped exercises, Make an exercise, the class gallery."""
        if not any(t.teach for t in self.tools):
            return []
        from lib.widgets.exercise_panel import exercise_menu
        try:
            return exercise_menu()
        except Exception:
            log.exception("listing the exercises failed")
            return []

    def _sync_examples(self, force: bool = False) -> None:
        """Show in the menu what the active tab shows (an example, an exercise, or nothing)."""
        i = self.active_index
        shown = self._shown[i]
        label = next((lab for lab, v in self._menu if v == shown), None) if shown is not None else None
        if label is None:
            shown = None
        edited = shown is not None and self._edited[i]
        # "(edited)" goes last: the browser's <select> sends the index chosen, so entries that
        # moved when it came or went opened the entry next to the one a person had picked
        extra = [(f"{label} (edited)", EDITED)] if edited else []
        options = self._menu + extra
        value = EDITED if edited else shown
        if not force and tuple(options) == tuple(self.examples.options) and self.examples.value == value:
            return
        self._resetting = True
        try:
            if force or tuple(options) != tuple(self.examples.options):
                self.examples.options = options
            self.examples.value = value
        finally:
            self._resetting = False

    def _opened(self, i: int, value) -> str:
        """Tab ``i`` now shows menu entry ``value`` (an example or exercise), or a file (None).

        Returns words for the message when this ends or keeps an exercise open in the tab."""
        self._shown[i] = value
        self._edited[i] = False
        page = self._pages[i]
        self._shown_doc[i] = page.document() if (value is not None and page is not None) else None
        if i == self.active_index:
            self._sync_examples()
        if self.teach is not None and self.teach.tab == i and (value is None or value[0] != "exercise"):
            return self.teach.replaced(i)
        return ""

    @contextlib.contextmanager
    def _replacing(self, i: int):
        """While a document replaces tab ``i``'s, its change notices are no edits (an exercise
        refuses edits of locked parts, not the opening of another document)."""
        self.replacing.add(i)
        try:
            yield
        finally:
            self.replacing.discard(i)

    def teach_panel(self):
        """The exercise panel, built the first time an exercise or a teacher's entry is used."""
        if self.teach is None:
            from lib.widgets.exercise_panel import ExercisePanel
            self.teach = ExercisePanel(self)
        return self.teach

    def show_teach(self, panel) -> None:
        """Put the panel between the message line and the tabs (once); it floats over the tab bar."""
        if panel.widget not in self.widget.children:
            children = list(self.widget.children)
            children.insert(children.index(self.tabs), panel.widget)
            self.widget.children = tuple(children)

    def _track_edit(self, i: int) -> None:
        """After a change in tab ``i``: is its example still as opened (undo may bring it back)?"""
        if self._shown[i] is None or self._pages[i] is None:
            return
        try:
            edited = self._pages[i].document() != self._shown_doc[i]
        except Exception:
            edited = True
        if edited != self._edited[i]:
            self._edited[i] = edited
            if i == self.active_index:
                self._sync_examples()

    def _initial_example(self, i: int) -> None:
        """The example a tab opens with, found by its document's name in the example files."""
        page = self._pages[i]
        doc = page.document() if page is not None else None
        name = getattr(doc, "name", "") or getattr(getattr(doc, "program", None), "name", "")
        if not name:
            return
        for label, path in self._tab_examples(i):
            try:
                head = pathlib.Path(path).read_text(errors="replace")[:4000]
            except OSError:
                continue
            m = re.search(r'"name"\s*:\s*("(?:[^"\\]|\\.)*")', head)
            try:
                if m and json.loads(m.group(1)) == name:
                    self._opened(i, (i, path))
                    return
            except ValueError:
                continue

    def _example_chosen(self, change) -> None:
        value = change["new"]
        if value is None or self._resetting or value == EDITED:
            return
        try:
            if isinstance(value[0], str):       # an exercise, or a teacher's entry
                self.teach_panel().choose(value)
                return
            self._open_example(*value)
        finally:
            self._sync_examples(force=True)

    def _open_example(self, i: int, path: str) -> None:
        name = pathlib.Path(path).name
        data = pathlib.Path(path).read_bytes()
        doc = load_document(data)
        if isinstance(doc, Project):
            self.open_project(doc, f"example {name}")
            return
        page = self.page(i)
        before = page.document()
        try:
            with self._replacing(i):
                page.set_document(doc)
        except DocumentError as exc:
            raise ValueError(plain_document_error(exc, data)) from None
        self._select(i)
        note = self._opened(i, (i, path))
        self.status(f"Opened example {name}{self.way_back(i, before)}{note}", index=i)
        self._page_changed(i)

    # ---- autosave --------------------------------------------------------------------------------
    def document_changed(self, page: Optional[Page]) -> None:
        """A page's document or result changed: keep the project in the browser."""
        self._page_changed(self._index(page))

    def _page_changed(self, i: int) -> None:
        if self._pages[i] is None:
            return
        if self.teach is not None:     # refuses an edit of a locked part, or checks the edit
            try:
                self.teach.document_changed(i)
            except Exception as exc:
                log.exception("exercise check failed")
                self.error(f"Checking the exercise failed: {plain_message(exc)}", index=i)
        self._track_edit(i)
        self._autosave(self._pages[i], edited=True)

    def _autosave(self, page: Page, edited: bool = True) -> None:
        try:
            parts = {k: None for k in page.keys()}
            parts.update({k: v for k, v in page.project_parts().items() if k in parts})
            self.storage.store(parts, edited=edited)
        except Exception as exc:
            log.exception("autosave failed")
            self.error(f"Keeping the work in this browser failed: {plain_message(exc)}; use Save", page=page)

    def view_changed(self, page: Optional[Page]) -> None:
        """A page's view settings changed (zoom, pan): kept with the work in the browser; a view
        is no edit, so it alone makes no Restore offer."""
        try:
            self.storage.keep_views({p.title: v for p in self.pages if (v := p.view_settings())})
        except Exception as exc:
            log.exception("keeping the view failed")
            self.error(f"Keeping the view in this browser failed: {plain_message(exc)}", page=page)

    def _restore_views(self, views: str) -> None:
        """Give each built tab its view settings from the browser's copy (a bad one is skipped)."""
        if not views:
            return
        try:
            table = json.loads(views)
        except ValueError:
            log.warning("the browser's views are not JSON")
            return
        if not isinstance(table, dict):
            return
        for p in self.pages:
            settings = table.get(p.title)
            if isinstance(settings, dict):
                try:
                    p.set_view_settings(settings)
                except Exception:
                    log.exception("restoring the view of %s failed", p.title)
        self.view_changed(None)

    def project(self) -> Project:
        """What Save downloads now: the project file of the parts kept in the browser
        (``ProjectStorage.project_json``; every built tab's parts are kept from when it is built)."""
        return load_document(self.storage.project_json())

    def _storage_message(self, _widget, content, _buffers) -> None:
        if isinstance(content, dict) and content.get("type") == "saved":
            self.status(saved_message(content), index=self.active_index)
        if isinstance(content, dict) and content.get("type") == "storage_error":
            self.error("This browser would not keep a copy of the work (its storage is full or off); "
                       "use Save to keep it", index=self.active_index)

    # ---- export ----------------------------------------------------------------------------------
    def export_entries(self, page: Page) -> list[tuple[str, str, str, Callable[[], bytes]]]:
        """What Export offers for a tab: PNG, SVG, its document, DXF/IFC, and the page's own."""
        base = _slug(page.title, "view")
        doc = page.document()
        entries: list = []
        entries.append(("PNG", f"{base}.png", "image/png", page.png))
        entries.append(("SVG", f"{base}.svg", "image/svg+xml", lambda: (page.svg() or "").encode() or None))
        if doc is not None:
            name = _slug(getattr(doc, "name", ""), document_type(doc))
            entries.append(("Document (JSON)", f"{name}.json", "application/json", lambda: doc.to_json().encode()))
        extra = list(page.exports())
        taken = {fn.rsplit(".", 1)[-1].lower() for _, fn, _, _ in extra}
        exchange = _exchange()
        if exchange is not None and doc is not None:
            try:
                formats = [f for f in exchange.formats_for(doc) if f in ("dxf", "ifc") and f not in taken]
            except Exception:
                log.exception("formats_for failed")
                formats = []
            for fmt in formats:
                try:
                    filename = exchange.filename_for(doc, fmt) if hasattr(exchange, "filename_for") else ""
                except Exception:
                    filename = ""
                entries.append((fmt.upper(), filename or f"{base}.{fmt}",
                                exchange.MIME.get(fmt, "application/octet-stream"),
                                lambda fmt=fmt: exchange.export(doc, fmt)))
        entries.extend(extra)
        return entries

    def export(self) -> None:
        """Show this tab's exports: pictures and its document as links at once; the files for other
        programs (DXF, IFC, a page's own) as buttons that are made when clicked (ifcopenshell and
        ezdxf load then, and a file nobody asked for is never computed)."""
        i = self.active_index
        page = self.page(i)
        links, buttons, failed = [], [], []
        for label, filename, mime, make in self.export_entries(page):
            if label not in CHEAP_EXPORTS:
                buttons.append(self._export_button(i, label, filename, mime, make))
                continue
            try:
                data = make()
            except Exception as exc:
                log.exception("export %s failed", label)
                failed.append(f"{label} ({plain_message(exc)})")
                continue
            if data:
                ident = f"archistat-{_slug(label, 'file').split('_')[0]}"
                links.append(download_link(label, filename, mime, bytes(data), ident))
        if not links and not buttons:
            raise ValueError(f"the {page.title} tab has nothing to export" + (f": {'; '.join(failed)}" if failed else ""))
        self.export_links.value = "Download: " + " ".join(links)
        self.export_buttons.children = tuple(buttons)
        names = ", ".join(re.findall(r">([^<]+)</a>", " ".join(links)) + [b.description for b in buttons])
        note = f"; not available: {'; '.join(failed)}" if failed else ""
        self.status(f"Export ready: click {names} to download{note}", index=i)

    def _export_button(self, i: int, label: str, filename: str, mime: str, make) -> W.Button:
        button = W.Button(description=label, tooltip=f"Download {filename}", layout=W.Layout(width="auto"))
        button.add_class(f"archistat-export-{_slug(label, 'file').split('_')[0]}")

        def click(_b):
            t0 = time.perf_counter()
            data = make()
            if not data:
                raise ValueError(f"the {self.tools[i].title} tab has no {label} to give")
            self.storage.download(filename, mime, bytes(data))
            self.status(f"{label} made in {time.perf_counter() - t0:.1f} s: {filename} ({len(data) / 1e3:.0f} kB) "
                        "is downloading", index=i)
        button.on_click(guard(lambda m: self.error(m, index=i), f"Export {label}")(click))
        return button

    def _clear_export(self) -> None:
        self.export_links.value = ""
        self.export_buttons.children = ()


#: The app :func:`prebuild` made in this process, and the process it was made in.
_PREBUILT: Optional[App] = None
_PREBUILT_PID = 0


def prebuild() -> bool:
    """Build the app now, before this process is a kernel, for the kernels forked from it.

    ``lib.serving.KernelFactory`` calls this in its warm process once the modules are loaded:
    every kernel forked after it finds the app built (:meth:`App.ready`), so a class's pages
    cost no App() each (about 0.3 CPU-s a page on 2 cores). Built with ``defer_start``: nothing
    of this process's environment or threads goes into it. Returns False, keeping nothing, if
    building failed or started a thread (a fork copies no thread: the kernel would miss it).
    """
    global _PREBUILT, _PREBUILT_PID
    import threading
    before = set(threading.enumerate())
    try:
        app = App(defer_start=True)
    except Exception:
        log.exception("building the app before the kernels failed: each kernel builds its own")
        return False
    if set(threading.enumerate()) - before:
        log.warning("building the app started a thread: each kernel builds its own")
        return False
    _PREBUILT, _PREBUILT_PID = app, os.getpid()
    return True


def _in_a_forked_kernel() -> bool:
    """This process is a running kernel, forked from the one that prebuilt the app."""
    if os.getpid() == _PREBUILT_PID:
        return False
    try:
        from ipykernel.kernelbase import Kernel
    except ImportError:
        return False
    return Kernel.initialized()


def _bind_comms_to_this_kernel() -> None:
    """Give every comm made before this process was a kernel (the prebuilt app's) this kernel.

    ipykernel's comm finds its kernel on its first message, and the prebuilt app's comms sent
    none; ipywidgets sends a widget's updates and custom messages only through a comm whose
    kernel is set, so without this the page would get the first state and nothing after."""
    import comm
    from ipykernel.kernelbase import Kernel
    kernel = Kernel.instance()
    for c in list(comm.get_comm_manager().comms.values()):
        if getattr(c, "kernel", kernel) is None:
            c.kernel = kernel


def _exchange():
    """``lib.exchange`` if it is installed here (imported on first Export, not at start)."""
    try:
        module = importlib.import_module("lib.exchange")
    except ImportError:
        return None
    if not all(hasattr(module, n) for n in ("formats_for", "export", "MIME")):
        return None
    return module

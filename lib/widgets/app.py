"""The Archistat app shell: header (New, Open, Save, Examples, Export), tool tabs, status line.

Each tool contributes a ``Page`` (``lib.widgets.page``); a tool's page appears once its
module exists. The first tab is the plan editor, which becomes the Structure page when
``lib.widgets.structural_page`` is present. The header routes documents by type: Open and
Examples go to the active tab if it handles the document's type, else to the first tab
that does. A failing action leaves every document as it was and says why in the status line.
"""
from __future__ import annotations

import base64
import html
import importlib
import importlib.util
import logging
import pathlib
import re
from typing import Optional

import ipywidgets as W

from lib.model import load_document
from lib.widgets.page import BackgroundRunner, Page, guard, plain_message, take_upload
from lib.widgets.plan_editor import PlanEditor
from lib.widgets.plan_page import PlanPage, load_building, DEFAULT_EXAMPLE

log = logging.getLogger("archistat")

TOOL_PAGES = (("lib.widgets.precast_page", "PrecastPage"), ("lib.widgets.masonry_page", "MasonryPage"),
              ("lib.widgets.irregular_page", "IrregularPage"))
STRUCTURE_PAGE = ("lib.widgets.structural_page", "StructurePage")
MAX_UPLOAD_BYTES = 8 * 1024 * 1024

CSS = """<style>
.archistat-status {font: 13px sans-serif; padding: 4px 8px; border-radius: 3px; background: #f2f5fa; min-height: 18px}
.archistat-status.error {background: #fdecec; color: #a4161a}
.archistat-link {display: inline-block; padding: 4px 12px; margin: 0 2px; border: 1px solid #c5cbd6;
  background: #f5f7fa; color: #1b1f24 !important; text-decoration: none; font: 13px sans-serif; border-radius: 2px;
  line-height: 20px}
.archistat-link:hover {background: #e9edf3}
.archistat-title {font: 600 17px sans-serif; padding: 4px 12px 0 0}
</style>"""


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


class App:
    """Build the app; ``App().widget`` is what ``app.ipynb`` displays."""

    def __init__(self):
        self.status_line = W.HTML(CSS + '<div class="archistat-status">Ready.</div>')
        self.runner = BackgroundRunner(self.error, self.status)
        self.pages: list[Page] = []
        self._resetting = False
        editor = PlanEditor(load_building(DEFAULT_EXAMPLE), self.status, self.error,
                            on_change=lambda _e: self.document_changed(self.pages[0] if self.pages else None))
        self.editor = editor
        first = self._make_page(STRUCTURE_PAGE, editor) if _module_exists(STRUCTURE_PAGE[0]) else None
        self.pages.append(first or PlanPage(self, editor))
        for spec in TOOL_PAGES:
            if _module_exists(spec[0]):
                page = self._make_page(spec)
                if page is not None:
                    self.pages.append(page)
        self.tabs = W.Tab(children=[p.widget for p in self.pages])
        for i, p in enumerate(self.pages):
            self.tabs.set_title(i, p.title)
        self.tabs.observe(lambda _c: self._refresh_save(), names="selected_index")

        self.new_button = W.Button(description="New", tooltip="Start a new document in this tab",
                                   layout=W.Layout(width="auto"))
        self.new_button.on_click(guard(self.error, "New")(lambda _b: self.new()))
        self.upload = W.FileUpload(accept=".json,application/json", multiple=False, description="Open",
                                   layout=W.Layout(width="auto"))
        self.upload.observe(guard(self.error, "Open")(self._uploaded), names="value")
        self.save_link = W.HTML("")
        self.examples = W.Dropdown(options=self._example_options(), value=None, description="Examples",
                                   layout=W.Layout(width="300px"), style={"description_width": "64px"})
        self.examples.observe(guard(self.error, "Open example")(self._example_chosen), names="value")
        self.export_button = W.Button(description="Export", tooltip="PNG and SVG of the current view",
                                      layout=W.Layout(width="auto"))
        self.export_button.on_click(guard(self.error, "Export")(lambda _b: self.export()))
        self.export_links = W.HTML("")
        header = W.HBox([W.HTML('<span class="archistat-title">Archistat</span>'), self.new_button, self.upload,
                         self.save_link, self.examples, self.export_button, self.export_links],
                        layout=W.Layout(align_items="center", flex_flow="row wrap"))
        self.widget = W.VBox([header, self.tabs, self.runner.widget, self.status_line])
        self._refresh_save()

    def _make_page(self, spec, *args) -> Optional[Page]:
        module, cls = spec
        try:
            return getattr(importlib.import_module(module), cls)(self, *args)
        except Exception as exc:
            log.exception("page %s failed to start", cls)
            self.error(f"The {cls.replace('Page', '')} tab could not start: {plain_message(exc)}")
            return None

    # ---- status -------------------------------------------------------------------------------
    def status(self, message: str) -> None:
        self.status_line.value = CSS + f'<div class="archistat-status">{html.escape(message)}</div>'

    def error(self, message: str) -> None:
        log.warning("%s", message)
        self.status_line.value = CSS + f'<div class="archistat-status error">⚠ {html.escape(message)}</div>'

    @property
    def status_text(self) -> str:
        return html.unescape(re.sub(r"<[^>]+>", "", self.status_line.value.split("</style>")[-1])).strip()

    # ---- documents ------------------------------------------------------------------------------
    @property
    def active(self) -> Page:
        return self.pages[self.tabs.selected_index or 0]

    def page_for(self, doc_type: str) -> Page:
        if doc_type in self.active.document_types:
            return self.active
        for p in self.pages:
            if doc_type in p.document_types:
                return p
        raise ValueError(f"no tab of this app opens {doc_type} documents")

    def open_document(self, doc, source: str = "") -> Page:
        kind = type(doc).__name__.lower()
        page = self.page_for(kind)
        page.set_document(doc)  # raises with a message and changes nothing if refused
        self.tabs.selected_index = self.pages.index(page)
        self._refresh_save()
        self.status(f"Opened {source or kind}" + (f" in the {page.title} tab" if len(self.pages) > 1 else ""))
        return page

    def send(self, doc) -> None:
        """Open a document produced by one tool in the tab that edits its type."""
        self.open_document(doc, f"the {type(doc).__name__.lower()} from {self.active.title}")

    def open_bytes(self, data: bytes, name: str = "file") -> None:
        if len(data) > MAX_UPLOAD_BYTES:
            raise ValueError(f"{name} is {len(data) / 1e6:.1f} MB, over the {MAX_UPLOAD_BYTES // 2**20} MB limit")
        try:
            doc = load_document(data)
        except ValueError as exc:
            raise ValueError(f"{name} is not a valid Archistat document: {exc}") from None
        self.open_document(doc, name)

    def _uploaded(self, change) -> None:
        take_upload(self.upload, change, self.open_bytes)

    def new(self) -> None:
        doc = self.active.new_document()
        if doc is None:
            raise ValueError(f"the {self.active.title} tab has no new document")
        self.active.set_document(doc)
        self._refresh_save()
        self.status(f"New {type(doc).__name__.lower()}")

    def _example_options(self):
        opts = []
        for i, p in enumerate(self.pages):
            for label, path in p.examples():
                opts.append((f"{p.title}: {label}", (i, path)))
        return opts

    def _example_chosen(self, change) -> None:
        if change["new"] is None or self._resetting:
            return
        i, path = change["new"]
        try:
            doc = load_document(pathlib.Path(path).read_bytes())
            page = self.pages[i]
            page.set_document(doc)
            self.tabs.selected_index = i
            self._refresh_save()
            self.status(f"Opened example {pathlib.Path(path).name}")
        finally:
            self._resetting = True
            try:
                self.examples.value = None
            finally:
                self._resetting = False

    def document_changed(self, page: Optional[Page]) -> None:
        if page is None or page is self.active:
            self._refresh_save()

    def _refresh_save(self) -> None:
        try:
            doc = self.active.document()
            if doc is None:
                self.save_link.value = ""
                return
            name = _slug(getattr(doc, "name", ""), type(doc).__name__.lower()) + ".json"
            self.save_link.value = download_link("Save", name, "application/json", doc.to_json().encode(), "archistat-save")
            self.export_links.value = ""
        except Exception as exc:
            log.exception("save link failed")
            self.error(f"Save is unavailable: {plain_message(exc)}")

    def export(self) -> None:
        page = self.active
        links = []
        png = page.png()
        if png:
            links.append(download_link("PNG", f"{_slug(page.title, 'view')}.png", "image/png", png, "archistat-png"))
        svg = page.svg()
        if svg:
            links.append(download_link("SVG", f"{_slug(page.title, 'view')}.svg", "image/svg+xml", svg.encode(),
                                       "archistat-svg"))
        if not links:
            raise ValueError(f"the {page.title} tab has nothing to export")
        self.export_links.value = "Download: " + " ".join(links)
        self.status("Export ready: click PNG or SVG to download")

    def run_in_background(self, fn, on_done, label) -> None:
        self.runner.start(fn, on_done, label)

"""Exercises in the app: the Examples menu's "Exercises" group, the exercise panel, Submit, Make
an exercise from this, and the teacher's class gallery.

Opening an exercise puts its start in its tool's tab and shows the panel: a bar at the right of
the tab bar (the exercise, its ✓/✗ marks, the score, Task, Hint, Submit, ✕) and under it a card
floating over the tab's right side (the brief, every criterion with ✓ or ✗ and its value against
its target, the hints shown so far). Neither moves the canvas. After every change of the tab's
document the shell calls ``document_changed``: an edit that changes a locked part is refused
there (the page puts its previous document back through ``Page.refuse_edit`` and the message
says "The boundary is fixed in this exercise"); any other is checked with ``lib.teach.check``
and the panel is drawn again in the same callback.

Submit writes a submission document (``lib.teach.make_submission``): into the class folder when
``ARCHISTAT_CLASS_DIR`` is set (JupyterHub: one file per user and exercise, the user from
``JUPYTERHUB_USER``), else as a download; the message says where it went.

Teachers: on a server with a class folder, a user named in ``ARCHISTAT_TEACHERS`` (user names,
separated by commas or spaces) or an admin of the hub sees "Class gallery" in the menu: every
submission of the class by exercise, best first, and any two of one exercise side by side with
their drawings and criteria. The admin flag is the hub API's (``GET /hub/api/user`` with the
server's own token, asked once in a thread so the first page does not wait); JupyterHub's
``JUPYTERHUB_ADMIN_ACCESS`` is not used, since the hub sets it on every user's server when it
lets admins reach servers, so it does not say who is an admin.

Nothing here is built before it is used: the menu entries are read from the head of each
exercise file (no ``lib.teach`` import, no solver at start), and the panel's widgets are made
when the first exercise opens.
"""
from __future__ import annotations

import html
import json
import logging
import os
import pathlib
import re
from typing import Optional

import ipywidgets as W

from lib.widgets.page import BuiltOnUse, guard

log = logging.getLogger("archistat")

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXERCISES_DIR = ROOT / "examples" / "exercises"
TEACHERS_ENV = "ARCHISTAT_TEACHERS"
TOOL_ORDER = ("structure", "masonry", "precast", "irregular")
TOOL_TITLES = {"structure": "Structure", "masonry": "Masonry", "precast": "Precast", "irregular": "Irregular"}
#: The document type each tool's exercises check (``lib.model.exercise.TOOL_DOCUMENT_TYPES``).
TOOL_KINDS = {"structure": "building", "masonry": "assembly", "precast": "layout", "irregular": "irregular"}
MENU_GROUP = "Exercises · "
MAKE = ("make", "")
GALLERY = ("gallery", "")

#: Criterion names in words (goals, then locked parts).
LABELS = {"stable": "Stable", "rules": "No rule broken", "max_added_columns": "Columns added",
          "max_added_beams": "Beams added", "stands": "Stands", "max_weight_kN": "Weight of the blocks",
          "max_cut_panels": "Cut panels", "max_area_error": "Worst room's area error",
          "connections": "Connections", "max_topology_error": "Missing connections",
          "boundary": "Boundary as given", "projections": "Projections as given", "rooms": "Rooms as given",
          "stairs": "Stairs as given", "voids": "Voids as given", "openings": "Openings as given",
          "materials": "Materials as given", "supports": "Supports as given", "blocks": "Number of blocks as given",
          "outline": "Outline as given", "program": "Program as given"}

CSS = """<style>
.archistat-teach {position: relative; height: 0; overflow: visible !important; z-index: 25; flex: 0 0 auto}
.archistat-teach-bar {position: absolute; right: 0; top: 0; height: 27px; display: flex; align-items: center;
  gap: 4px; overflow: visible !important; background: var(--jp-layout-color0, white); padding-left: 8px;
  font: 13px sans-serif}
.archistat-teach-bar .widget-button {height: 25px; line-height: 23px; padding: 0 10px; margin: 0}
.archistat-teach-title {font: 600 13px sans-serif; white-space: nowrap; max-width: 260px; overflow: hidden;
  text-overflow: ellipsis}
.archistat-teach-marks {white-space: nowrap; font: 13px sans-serif}
.archistat-teach-marks .ok, .archistat-criterion.ok .mark {color: #1a7f37}
.archistat-teach-marks .no, .archistat-criterion.no .mark {color: #a4161a}
.archistat-teach-card {position: absolute; right: 0; top: 78px; width: 430px; max-height: calc(100vh - 230px);
  overflow-y: auto !important; background: white; border: 1px solid #c5cbd6; border-radius: 4px;
  box-shadow: 0 4px 14px rgba(0,0,0,.16); padding: 10px 12px; box-sizing: border-box; font: 13px sans-serif}
.archistat-teach-card .widget-html-content {white-space: normal; line-height: 18px}
/* the card scrolls: its rows keep their height rather than shrink under one another */
.archistat-teach-card > *, .archistat-teach-card .widget-vbox > * {flex-shrink: 0}
.archistat-brief {font: 13px/19px sans-serif; margin: 0 0 8px 0}
.archistat-criteria {border-collapse: collapse; width: 100%; margin: 4px 0 8px 0}
.archistat-criteria td {padding: 2px 4px; vertical-align: top; border-top: 1px solid #e3e7ee; font: 13px/17px sans-serif}
.archistat-criterion .mark {font-size: 15px; width: 18px}
.archistat-criterion .against {white-space: nowrap; text-align: right; color: #1b1f24}
.archistat-criterion .why {color: #4a5260; font-size: 12px}
.archistat-score {font: 600 14px sans-serif; margin: 2px 0 6px 0}
.archistat-hints li {margin-bottom: 4px}
.archistat-teach-card.wide {width: min(760px, calc(100vw - 40px))}
.archistat-compare {display: flex; gap: 10px}
.archistat-compare > div {flex: 1 1 0; min-width: 0}
.archistat-compare svg {width: 100%; height: auto; border: 1px solid #e3e7ee}
@media (max-width: 1150px) {
  .archistat-teach {height: auto}
  .archistat-teach-bar {position: static; justify-content: flex-end}
}
</style>"""


# ---- the menu: read without lib.teach --------------------------------------------------------------
def _field(head: str, key: str) -> Optional[str]:
    m = re.search(r'"%s"\s*:\s*("(?:[^"\\]|\\.)*")' % key, head)
    if not m:
        return None
    try:
        return json.loads(m.group(1))
    except ValueError:
        return None


def listed_exercises(directory: pathlib.Path = EXERCISES_DIR) -> list[tuple[str, str, str, str]]:
    """``(id, title, tool, path)`` of the exercise files, as ``lib.teach.shipped_exercises`` orders
    them (by tool, then file name), read from each file's first 4 kB: the menu is built at start,
    before anything imports the checks or a solver. Opening one reads it strictly."""
    rows = []
    for path in sorted(pathlib.Path(directory).glob("*.json")):
        try:
            head = path.read_text(errors="replace")[:4000]
        except OSError:
            continue
        if _field(head, "type") != "exercise":
            continue
        ident, title, tool = _field(head, "id"), _field(head, "title"), _field(head, "tool")
        if not ident or tool not in TOOL_ORDER:
            continue
        rows.append((ident, title or "", tool, str(path)))
    rows.sort(key=lambda r: (TOOL_ORDER.index(r[2]), pathlib.Path(r[3]).name))
    return rows


def teachers() -> set[str]:
    """The user names in ``ARCHISTAT_TEACHERS``."""
    return {n for n in re.split(r"[,\s]+", os.environ.get(TEACHERS_ENV, "")) if n}


_HUB_ADMIN: dict[str, bool] = {}    # the hub's answer, once per server process


def hub_admin(timeout_s: float = 3.0) -> Optional[bool]:
    """The hub's admin flag of this server's user, or None outside a hub or when it does not answer.

    ``GET $JUPYTERHUB_API_URL/user`` with the server's own token (``JUPYTERHUB_API_TOKEN``): the
    hub gives a token's owner its name and admin flag (its "identify" scopes) whatever else the
    token may do. Asked once per process.
    """
    url, token = os.environ.get("JUPYTERHUB_API_URL", ""), os.environ.get("JUPYTERHUB_API_TOKEN", "")
    if not url or not token:
        return None
    if url not in _HUB_ADMIN:
        import urllib.request
        req = urllib.request.Request(url.rstrip("/") + "/user", headers={"Authorization": f"token {token}"})
        try:
            with urllib.request.urlopen(req, timeout=timeout_s) as r:
                model = json.loads(r.read(100_000))
        except (OSError, ValueError):
            log.warning("the hub did not say whether this user is an admin")
            return None
        _HUB_ADMIN[url] = bool(isinstance(model, dict) and model.get("admin") is True)
    return _HUB_ADMIN[url]


def is_teacher(user: Optional[str] = None, ask_hub: bool = False) -> bool:
    """Whether the user of this server (``JUPYTERHUB_USER``) is one of the class's teachers: named
    in ``ARCHISTAT_TEACHERS``, or (``ask_hub``) an admin of the hub."""
    user = user if user is not None else os.environ.get("JUPYTERHUB_USER", "").strip()
    if bool(user) and user in teachers():
        return True
    if ask_hub or os.environ.get("JUPYTERHUB_API_URL", "") in _HUB_ADMIN:
        return bool(hub_admin())
    return False


def ask_hub_then(done) -> None:
    """Ask the hub for the admin flag in a thread (the first page does not wait for it) and call
    ``done()`` when it says this user is an admin and there is a class folder."""
    if class_folder() is None or not os.environ.get("JUPYTERHUB_API_URL") or is_teacher():
        return
    import threading

    def run():
        try:
            if hub_admin():
                done()
        except Exception:
            log.exception("asking the hub for the admin flag")
    threading.Thread(target=run, name="archistat-hub-admin", daemon=True).start()


def class_folder() -> Optional[pathlib.Path]:
    value = os.environ.get("ARCHISTAT_CLASS_DIR", "").strip()
    return pathlib.Path(value) if value else None


def exercise_menu(directory: pathlib.Path = EXERCISES_DIR) -> list[tuple[str, tuple[str, str]]]:
    """The Examples menu's "Exercises" group: every exercise, then Make an exercise from this, and
    the class gallery for a teacher on a server with a class folder."""
    opts = [(f"{MENU_GROUP}{TOOL_TITLES[tool]}: {ident} {title}".rstrip(), ("exercise", path))
            for ident, title, tool, path in listed_exercises(directory)]
    opts.append((f"{MENU_GROUP}Make an exercise from this tab…", MAKE))
    if is_teacher() and class_folder() is not None:
        opts.append((f"{MENU_GROUP}Class gallery (teacher)…", GALLERY))
    return opts


# ---- words for values -------------------------------------------------------------------------------
def _number(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def value_text(name: str, value) -> str:
    """A criterion's measured value in words: ``yes``/``no``, a count, kN, a per cent."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if name.endswith("area_error") and isinstance(value, (int, float)):
        return f"{100 * value:.1f} %"
    if name.endswith("_kN") and isinstance(value, (int, float)):
        return f"{value:.1f} kN"
    return _number(value)


def target_text(name: str, target) -> str:
    """A criterion's target in words: ``yes``, ``≤ 2``, ``≤ 10.0 %``, ``as given``."""
    if isinstance(target, bool):
        return "yes" if target else "no"
    if name.startswith("max_"):
        return "≤ " + value_text(name, target)
    return str(target)


def against_text(c: dict) -> str:
    """A criterion of a check's JSON as "value / target" ("as given" or "changed" for a locked part)."""
    name, value, target = str(c.get("name")), c.get("value"), c.get("target")
    if target == "as given":
        return "as given" if c.get("passed") else "changed"
    return f"{value_text(name, value)} / {target_text(name, target)}"


def marks_html(result) -> str:
    marks = "".join(f'<span class="{"ok" if c.passed else "no"}" title="{html.escape(LABELS.get(c.name, c.name))}">'
                    f'{"✓" if c.passed else "✗"}</span>' for c in result.criteria)
    met = sum(c.passed for c in result.criteria)
    return (f'<span class="archistat-teach-marks">{marks} {met}/{len(result.criteria)} · '
            f'score {result.score}</span>')


def criteria_table(result) -> str:
    """Every criterion: ✓ or ✗, its name, its value against its target, and the check's sentence."""
    rows = []
    locked = set(getattr(result, "locked", ()))
    for c in result.criteria:
        if c.name in locked:     # one line each: "as given" needs no sentence until it fails
            why = "" if c.passed else f'<br><span class="why">{html.escape(c.text)}</span>'
            rows.append(f'<tr class="archistat-criterion {"ok" if c.passed else "no"}" data-name="{html.escape(c.name)}">'
                        f'<td class="mark">{"✓" if c.passed else "✗"}</td>'
                        f'<td>{html.escape(LABELS.get(c.name, c.name))}{why}</td>'
                        f'<td class="against">{"as given" if c.passed else "changed / as given"}</td></tr>')
            continue
        rows.append(f'<tr class="archistat-criterion {"ok" if c.passed else "no"}" data-name="{html.escape(c.name)}">'
                    f'<td class="mark">{"✓" if c.passed else "✗"}</td>'
                    f'<td><b>{html.escape(LABELS.get(c.name, c.name))}</b><br>'
                    f'<span class="why">{html.escape(c.text)}</span></td>'
                    f'<td class="against">{html.escape(value_text(c.name, c.value))} / '
                    f'{html.escape(target_text(c.name, c.target))}</td></tr>')
    return (f'<div class="archistat-score">Score {result.score} / 100'
            + (" — every criterion is met: Submit it" if result.passed else "") + "</div>"
            f'<table class="archistat-criteria"><tr><td></td><td><i>criterion</i></td>'
            f'<td class="against"><i>now / target</i></td></tr>{"".join(rows)}</table>')


class ExercisePanel(BuiltOnUse):
    """The exercise panel of one app (built by ``App.teach_panel()`` on first use).

    Parameters
    ----------
    app : lib.widgets.app.App
        The shell: its tabs, messages, storage (downloads) and menu.
    """

    _BUILT_ON_USE = dict.fromkeys(("widget", "bar", "card", "title", "marks", "task_button", "hint_button",
                                   "submit_button", "close_button", "brief", "criteria", "hints", "name",
                                   "exercise_box"), "_build")
    _BUILT_ON_USE.update(dict.fromkeys(("make_box", "make_fields", "make_goals", "make_locks", "make_button"),
                                       "_build_make"))
    _BUILT_ON_USE.update(dict.fromkeys(("gallery_box", "gallery_list", "gallery_left", "gallery_right",
                                        "gallery_compare", "gallery_link"), "_build_gallery"))

    def __init__(self, app):
        self.app = app
        self.exercise = None        # the Exercise open, if any
        self.path: Optional[str] = None
        self.tab: Optional[int] = None
        self.result = None          # lib.teach.CheckResult of the tab's document
        self.previous = None        # the last document that kept every locked part
        self.before = None          # the tab's document before the exercise opened
        self.hints_shown = 0
        self.mode = "closed"        # "exercise", "make", "gallery" or "closed"
        self.card_open = True
        self.refused = 0            # edits refused (tests)
        self.checks = 0
        self._refusing = False

    # ---- widgets ------------------------------------------------------------------------------------
    def _build(self) -> None:
        self.title = W.HTML("")
        self.title.add_class("archistat-teach-title")
        self.marks = W.HTML("")
        self.task_button = W.Button(description="Task ▾", tooltip="Show or hide the exercise's brief and criteria",
                                    layout=W.Layout(width="auto"))
        self.hint_button = W.Button(description="Hint", tooltip="Show the next hint", layout=W.Layout(width="auto"))
        self.submit_button = W.Button(description="Submit", button_style="primary",
                                      tooltip="Hand in this tab's document with its check",
                                      layout=W.Layout(width="auto"))
        self.close_button = W.Button(description="✕", tooltip="Close the exercise (the tab keeps its document)",
                                     layout=W.Layout(width="auto"))
        report = lambda m: self.app.error(m, index=self._index())   # noqa: E731
        self.task_button.on_click(guard(report, "Task")(lambda _b: self.toggle_card()))
        self.hint_button.on_click(guard(report, "Hint")(lambda _b: self.next_hint()))
        self.submit_button.on_click(guard(report, "Submit")(lambda _b: self.submit()))
        self.close_button.on_click(guard(report, "Close")(lambda _b: self.close()))
        self.bar = W.HBox([self.title, self.marks, self.task_button, self.hint_button, self.submit_button,
                           self.close_button])
        self.bar.add_class("archistat-teach-bar")
        self.brief = W.HTML("")
        self.criteria = W.HTML("")
        self.hints = W.HTML("")
        self.name = W.Text(placeholder="your name", description="Name",
                           tooltip="Your name goes into the submission", layout=W.Layout(width="260px"),
                           style={"description_width": "44px"})
        self.exercise_box = W.VBox([self.brief, self.criteria, self.hints, self.name])
        self.card = self._new_card([self.exercise_box])
        self.widget = W.Box([W.HTML(CSS), self.bar, self.card])
        self.widget.add_class("archistat-teach")

    @staticmethod
    def _new_card(children) -> W.VBox:
        card = W.VBox(list(children))
        card.add_class("archistat-teach-card")
        return card

    def _index(self) -> int:
        return self.tab if self.tab is not None else self.app.active_index

    # ---- the menu -----------------------------------------------------------------------------------
    def choose(self, value) -> None:
        """An entry of the menu's Exercises group was chosen."""
        kind, path = value
        if kind == "exercise":
            from lib.teach import read_exercise
            from lib.model import DocumentError
            try:
                exercise = read_exercise(path)
            except DocumentError as exc:
                raise ValueError(f"{pathlib.Path(path).name} is not an exercise Archistat can open: {exc}") from None
            self.open_exercise(exercise, value)
        elif kind == "make":
            self.open_make()
        elif kind == "gallery":
            self.open_gallery()

    # ---- an exercise ----------------------------------------------------------------------------------
    def tab_of(self, tool: str) -> int:
        for i, t in enumerate(self.app.tools):
            if t.teach == tool:
                return i
        raise ValueError(f"this app has no {TOOL_TITLES.get(tool, tool)} tab for the exercise")

    def open_exercise(self, exercise, value=None, source: str = "") -> None:
        """Put the exercise's start in its tab, show the panel and check the start."""
        from lib.teach import check
        i = self.tab_of(exercise.tool)
        page = self.app.page(i)
        before = page.document()
        before_doc = page.teach_document(TOOL_KINDS[exercise.tool])
        value = value or ("exercise", source or exercise.id)
        self.exercise = None            # the start is no edit to refuse
        with self.app._replacing(i):
            page.set_document(exercise.start)
        self.exercise, self.path, self.tab = exercise, value[1], i
        self.before = before_doc
        self.hints_shown, self.mode, self.card_open = 0, "exercise", True
        self.previous = page.teach_document(TOOL_KINDS[exercise.tool])
        self.result = check(exercise, self.previous) if self.previous is not None else None
        self.app.show_teach(self)
        self.app.storage.keep_exercise(exercise)
        self.app._select(i)
        self.app._opened(i, value)
        self.render()
        failing = len(self.result.failed) if self.result is not None else 0
        self.app.status(f"Opened exercise {exercise.id}, {exercise.title}: the task is on the right; "
                        f"{failing} of {len(self.result.criteria) if self.result else 0} criteria not met yet, "
                        "each shows ✓ once it is" + self.app.way_back(i, before), index=i)
        self.app._page_changed(i)

    def resume(self, exercise) -> tuple[int, str]:
        """Open ``exercise`` again over the document its tab holds (a Restore of the work done on
        it): checked as it is, when it keeps the locked parts. Returns its tab and words for the
        message."""
        from lib.teach import check, locked_violation
        i = self.tab_of(exercise.tool)
        page = self.app.page(i)
        doc = page.teach_document(TOOL_KINDS[exercise.tool])
        why = locked_violation(exercise, doc) if doc is not None else "the tab holds no document for it"
        if why:
            raise ValueError(f"the restored work does not keep exercise {exercise.id}'s locked parts ({why})")
        self.exercise, self.path, self.tab, self.before = exercise, exercise.id, i, None
        self.hints_shown, self.mode, self.card_open = 0, "exercise", True
        self.previous = doc
        self.result = check(exercise, doc)
        self.app.show_teach(self)
        self.app.storage.keep_exercise(exercise)
        self.render()
        return i, f"exercise {exercise.id} goes on where you left it (score {self.result.score})"

    def document_changed(self, i: int) -> None:
        """The tab's document changed: refuse an edit of a locked part, else check it again."""
        if self.exercise is None or i != self.tab or self._refusing or i in self.app.replacing:
            return      # a document opened in the tab is no edit: ``replaced`` decides
        from lib.teach import MismatchError, check, locked_violation
        page = self.app._pages[i]
        doc = page.teach_document(TOOL_KINDS[self.exercise.tool])
        if doc is None:
            return
        try:
            why = locked_violation(self.exercise, doc)
        except MismatchError:
            return
        if why and self.before is not None and doc == self.before:
            # Undo went back past the exercise's opening, to the plan the tab had before it:
            # that is leaving the exercise, not editing it
            ident = self.exercise.id
            self.close(say=False)
            noun = getattr(page, "document_noun", None) or self.app.tools[i].noun
            self.app.note(f"Undo brought back your {noun}, so exercise {ident} is closed (Redo goes back to its "
                          "start; the Examples menu opens it again)", index=i)
            return
        if why and self.previous is not None:
            self._refusing = True
            try:
                page.refuse_edit(self.previous)
            finally:
                self._refusing = False
            self.refused += 1
            noun = getattr(page, "document_noun", None) or self.app.tools[i].noun
            self.app.error(f"{why}: that edit was refused and the {noun} stays as it was", index=i)
            return
        self.previous = doc
        self.result = check(self.exercise, doc)
        self.checks += 1
        self.render()

    def replaced(self, i: int) -> str:
        """Another document was opened in the exercise's tab: the exercise goes on when it keeps the
        locked parts (a student's saved attempt), else it closes. Returns words for the message."""
        if self.exercise is None or i != self.tab:
            return ""
        from lib.teach import MismatchError, locked_violation
        doc = self.app._pages[i].teach_document(TOOL_KINDS[self.exercise.tool])
        try:
            why = locked_violation(self.exercise, doc) if doc is not None else "It is not this exercise's kind"
        except MismatchError as exc:
            why = str(exc)
        if why:
            ident = self.exercise.id
            self.close(say=False)
            return f"; exercise {ident} is closed (the Examples menu opens it again)"
        from lib.teach import check
        self.previous = doc
        self.result = check(self.exercise, doc)
        self.render()
        return f"; exercise {self.exercise.id} checks it"

    def next_hint(self) -> None:
        hints = self.exercise.hints if self.exercise is not None else ()
        if self.hints_shown >= len(hints):
            self.app.status("No more hints for this exercise" if hints else "This exercise has no hints",
                            index=self._index())
            return
        self.hints_shown += 1
        self.card_open = True
        self.render()
        self.app.status(f"Hint {self.hints_shown} of {len(hints)}: {hints[self.hints_shown - 1]}",
                        index=self._index())

    def toggle_card(self) -> None:
        self.card_open = not self.card_open
        self.render()

    def submit(self) -> None:
        """Write the submission: into the class folder when there is one, else as a download."""
        from lib.teach import current_user, make_submission, submission_filename, write_submission
        if self.exercise is None:
            raise ValueError("no exercise is open")
        i = self.tab
        doc = self.app._pages[i].teach_document(TOOL_KINDS[self.exercise.tool])
        if doc is None:
            raise ValueError("the tab holds nothing to submit yet")
        author = current_user() or self.name.value.strip()
        if not author:
            self.card_open = True
            self.render()
            raise ValueError("write your name in the exercise's Name field first: the submission carries it")
        sub = make_submission(self.exercise, doc, author)
        r = sub.result
        verdict = f"score {r['score']}, " + ("every criterion met" if r["passed"] else
                                             f"{sum(not c['passed'] for c in r['criteria'])} of "
                                             f"{len(r['criteria'])} criteria not met")
        folder = class_folder()
        if folder is not None:
            try:
                path = write_submission(sub, folder)
            except OSError as exc:
                log.exception("writing the submission failed")
                name = submission_filename(author, self.exercise.id)
                self.app.storage.download(name, "application/json", (sub.to_json() + "\n").encode())
                self.app.error(f"Submitted {self.exercise.id} ({verdict}) but the class folder refused it "
                               f"({exc.strerror or exc}): {name} is downloading instead; hand it in by hand",
                               index=i)
                return
            self.app.status(f"Submitted {self.exercise.id} as {author} ({verdict}): {path.name} is in the class "
                            "folder, where your teacher sees it; Submit again replaces it", index=i)
            return
        name = submission_filename(author, self.exercise.id)
        self.app.storage.download(name, "application/json", (sub.to_json() + "\n").encode())
        self.app.status(f"Submitted {self.exercise.id} as {author} ({verdict}): {name} is downloading; "
                        "hand that file in as your teacher asks", index=i)

    def close(self, say: bool = True) -> None:
        ident = self.exercise.id if self.exercise is not None else ""
        i = self._index()
        self.exercise, self.result, self.previous, self.mode = None, None, None, "closed"
        self.tab = None
        self.app.storage.keep_exercise(None)
        self.render()
        if say and ident:
            self.app.status(f"Closed exercise {ident}; the tab keeps what it shows", index=i)

    # ---- render --------------------------------------------------------------------------------------
    def render(self) -> None:
        """Set every widget of the panel from its state."""
        ex = self.exercise
        shown = self.mode != "closed"
        self.widget.layout.display = "" if shown else "none"
        if not shown:
            return
        is_exercise = self.mode == "exercise" and ex is not None
        for b in (self.hint_button, self.submit_button, self.task_button):
            b.layout.display = "" if is_exercise else "none"
        here = not is_exercise or self.app.active_index == self.tab    # the card only over its own tab
        boxes = [self.exercise_box] if is_exercise else []
        if self.mode == "make":
            boxes = [self.make_box]
            self.title.value = "Make an exercise from this tab"
            self.marks.value = ""
        elif self.mode == "gallery":
            boxes = [self.gallery_box]
            self.title.value = "Class gallery"
            self.marks.value = ""
        if self.card.children != tuple(boxes):
            # another form in the card: a new box, so that it opens at its top (the browser keeps
            # a box's scroll: the gallery opened where the form before it had been scrolled to)
            old, self.card = self.card, self._new_card(boxes)
            self.widget.children = tuple(self.card if w is old else w for w in self.widget.children)
            old.close()
        self.card.layout.display = "" if (self.card_open and here) or not is_exercise else "none"
        self.task_button.description = "Task ▴" if self.card_open else "Task ▾"
        (self.card.add_class if self.mode == "gallery" else self.card.remove_class)("wide")
        if not is_exercise:
            return
        self.title.value = html.escape(f"Exercise {ex.id}: {ex.title}" if here else
                                       f"Exercise {ex.id} ({self.app.tools[self.tab].title} tab)")
        self.marks.value = marks_html(self.result) if self.result is not None else ""
        self.brief.value = (f'<p class="archistat-brief"><b>{html.escape(ex.title)}</b> '
                            f'({TOOL_TITLES[ex.tool]} tab). {html.escape(ex.brief)}</p>')
        self.criteria.value = criteria_table(self.result) if self.result is not None else ""
        hints = ex.hints[:self.hints_shown]
        left = len(ex.hints) - self.hints_shown
        self.hints.value = ((f'<ol class="archistat-hints">{"".join(f"<li>{html.escape(h)}</li>" for h in hints)}</ol>'
                             if hints else "")
                            + (f'<div class="why">{left} hint{"s" if left != 1 else ""} left: Hint shows the next</div>'
                               if left else ""))
        self.hint_button.disabled = left == 0
        self.hint_button.description = f"Hint ({left})" if ex.hints else "Hint"
        from lib.teach import current_user
        self.name.layout.display = "none" if current_user() else ""

    # ---- make an exercise from this -------------------------------------------------------------------
    def _build_make(self) -> None:
        self.make_fields = {
            "id": W.Text(description="Id", value="X1", layout=W.Layout(width="200px"),
                         style={"description_width": "60px"}),
            "title": W.Text(description="Title", layout=W.Layout(width="400px"), style={"description_width": "60px"}),
            "brief": W.Textarea(description="Brief", placeholder="What the student is to do, and why it matters",
                                layout=W.Layout(width="400px", height="90px"), style={"description_width": "60px"}),
            "hints": W.Textarea(description="Hints", placeholder="One hint a line, easiest first",
                                layout=W.Layout(width="400px", height="60px"), style={"description_width": "60px"}),
        }
        self.make_goals = {}
        self.make_locks = {}
        self.make_button = W.Button(description="Make and download", button_style="primary",
                                    tooltip="Write the exercise JSON (its start is this tab's document)",
                                    layout=W.Layout(width="auto"))
        self.make_button.on_click(guard(lambda m: self.app.error(m, index=self._index()),
                                        "Make an exercise")(lambda _b: self.make()))
        self.make_box = W.VBox()

    def open_make(self) -> None:
        """The form, pre-filled from the active tab's document and its current result."""
        from lib.model.exercise import GOALS, LOCKS
        from lib.teach import suggested_goals
        i = self.app.active_index
        tool = self.app.tools[i].teach
        if not tool:
            raise ValueError(f"the {self.app.tools[i].title} tab has no exercises")
        doc = self.app.page(i).teach_document(TOOL_KINDS[tool])
        if doc is None:
            raise ValueError(f"the {self.app.tools[i].title} tab holds no {TOOL_KINDS[tool]} to start from yet")
        suggested = suggested_goals(tool, doc)
        box = self.make_box          # built now, before the goals below are set
        self.make_tool, self.make_tab = tool, i
        rows = []
        self.make_goals = {}
        for goal, kind in GOALS[tool].items():
            use = W.Checkbox(value=goal in suggested, description=LABELS.get(goal, goal), indent=False,
                             layout=W.Layout(width="190px"))
            if kind == "true or false":
                value = W.Dropdown(options=[("yes", True), ("no", False)], value=bool(suggested.get(goal, True)),
                                   layout=W.Layout(width="90px"))
            elif kind == "a whole number":
                value = W.BoundedIntText(value=int(suggested.get(goal, 0)), min=0, max=10 ** 6,
                                         layout=W.Layout(width="90px"))
            else:
                value = W.BoundedFloatText(value=float(suggested.get(goal, 0.1)), min=0, max=1e9, step=0.01,
                                           layout=W.Layout(width="90px"))
            unit = {"kN": "kN", "a fraction": "(0.1 is 10 %)"}.get(kind, "at most" if goal.startswith("max_") else "")
            self.make_goals[goal] = (use, value)
            rows.append(W.HBox([use, value, W.HTML(f'<span class="why">{html.escape(unit)}</span>')]))
        self.make_locks = {part: W.Checkbox(value=False, description=LABELS.get(part, part), indent=False,
                                            layout=W.Layout(width="200px")) for part in LOCKS[tool]}
        name = getattr(doc, "name", "") or getattr(getattr(doc, "program", None), "name", "") or ""
        # the title filled in for the plan before follows the plan now; one the teacher typed stays
        title = self.make_fields["title"]
        if not title.value or title.value == getattr(self, "_filled_title", None):
            title.value = name
        self._filled_title = name
        box.children = (
            W.HTML(f'<p class="archistat-brief">The {self.app.tools[i].title} tab\'s document as it is now is the '
                   "start. The goals are filled in from its current result: set what the student must reach, "
                   "lock what they must not change, then write the brief.</p>"),
            self.make_fields["id"], self.make_fields["title"], self.make_fields["brief"],
            W.HTML("<b>Goals</b>"), *rows,
            W.HTML("<b>Locked parts</b> (must stay as in the start)"),
            W.GridBox(list(self.make_locks.values()), layout=W.Layout(grid_template_columns="200px 200px")),
            self.make_fields["hints"], self.make_button)
        self.mode, self.card_open = "make", True
        self.app.show_teach(self)
        self.render()
        self.app.status(f"Make an exercise from the {self.app.tools[i].title} tab: fill in the form on the right, "
                        "then Make and download", index=i)

    def made_exercise(self):
        """The exercise the form describes (``lib.teach.make_exercise``: a bad field is named)."""
        from lib.teach import make_exercise
        doc = self.app.page(self.make_tab).teach_document(TOOL_KINDS[self.make_tool])
        goals = {g: v.value for g, (use, v) in self.make_goals.items() if use.value}
        f = self.make_fields
        return make_exercise(doc, self.make_tool, id=f["id"].value.strip(), title=f["title"].value.strip(),
                             brief=f["brief"].value.strip(), goals=goals,
                             locked=[p for p, box in self.make_locks.items() if box.value],
                             hints=f["hints"].value.splitlines())

    def make(self) -> None:
        from lib.model import DocumentError
        try:
            ex = self.made_exercise()
        except DocumentError as exc:
            raise ValueError(f"the exercise was not made: {exc}") from None
        name = re.sub(r"[^A-Za-z0-9_-]+", "_", ex.id).strip("_") or "exercise"
        filename = f"{name}.exercise.json"
        self.app.storage.download(filename, "application/json", (ex.to_json() + "\n").encode())
        self.app.status(f"Made exercise {ex.id} ({len(ex.goals)} goal{'s' if len(ex.goals) != 1 else ''}, "
                        f"{len(ex.locked)} locked part{'s' if len(ex.locked) != 1 else ''}): {filename} is downloading; "
                        "Open opens it as an exercise, and students open it the same way", index=self.make_tab)
        self.last_made = ex

    # ---- the class gallery ----------------------------------------------------------------------------
    def _build_gallery(self) -> None:
        self.gallery_list = W.HTML("")
        self.gallery_left = W.Dropdown(description="Left", options=[], layout=W.Layout(width="200px"),
                                       style={"description_width": "40px"})
        self.gallery_right = W.Dropdown(description="Right", options=[], layout=W.Layout(width="200px"),
                                        style={"description_width": "40px"})
        self.gallery_compare = W.HTML("")
        self.gallery_link = W.HTML("")
        for d in (self.gallery_left, self.gallery_right):
            d.observe(guard(lambda m: self.app.error(m), "Compare")(lambda _c: self._compare()), names="value")
        self.gallery_box = W.VBox([self.gallery_list, W.HBox([self.gallery_left, self.gallery_right]),
                                   self.gallery_compare, self.gallery_link])

    def submissions(self) -> list[tuple]:
        """``(exercise id, author, result, submission, path, exercise)`` of every submission in the
        class folder, by exercise then best first, each checked again against its exercise
        (``lib.teach.load_class``, as the gallery page does)."""
        from lib.teach import load_class
        folder = class_folder()
        if folder is None:
            raise ValueError("this server has no class folder (ARCHISTAT_CLASS_DIR)")
        work = self._work = load_class(folder)      # the grades are read from the same check
        return [(e.exercise_id, e.author, e.result, e.submission, e.path, e.exercise)
                for _ident, entries in work.by_exercise() for e in entries]

    def open_gallery(self) -> None:
        if not is_teacher(ask_hub=True):
            raise ValueError("the class gallery is for the class's teachers (ARCHISTAT_TEACHERS, or the hub's admins)")
        rows = self.submissions()
        self._rows = rows
        by: dict[str, list] = {}
        for r in rows:
            by.setdefault(r[0], []).append(r)
        parts = []
        for ident, subs in by.items():
            items = "".join(f'<tr class="archistat-gallery-row"><td>{html.escape(a)}</td>'
                            f'<td>{"✓" if res.get("passed") else "✗"}</td><td>{int(res.get("score", 0))}</td>'
                            f'<td>{html.escape(s.submitted)}</td></tr>' for _e, a, res, s, _p, _x in subs)
            parts.append(f"<b>Exercise {html.escape(ident)}</b> ({len(subs)} submission{'s' if len(subs) != 1 else ''})"
                         f'<table class="archistat-criteria"><tr><td><i>author</i></td><td></td><td><i>score</i></td>'
                         f"<td><i>submitted</i></td></tr>{items}</table>")
        self.gallery_list.value = "".join(parts) or "<p>No submission in the class folder yet.</p>"
        options = [(f"{r[0]} · {r[1]} ({int(r[2].get('score', 0))})", k) for k, r in enumerate(rows)]
        self.gallery_left.options = options
        self.gallery_right.options = options
        if len(options) >= 2:
            self.gallery_left.value, self.gallery_right.value = 0, 1
        self._compare()
        from lib.widgets.app import download_link
        links = []
        try:
            from lib.teach import gallery_html
            page = gallery_html(class_folder(), entries=self._work).encode()
            links.append(download_link("The gallery page (HTML)", "gallery.html", "text/html", page))
        except Exception:
            log.exception("gallery_html")
        try:
            # author, exercise, passed, score: what an LMS gradebook imports
            from lib.teach import grades_csv
            grades = grades_csv(entries=self._work).encode()
            links.append(download_link("The grades (CSV, for the LMS)", "grades.csv", "text/csv", grades))
        except Exception:
            log.exception("grades_csv")
        self.gallery_link.value = " · ".join(links)
        self.mode, self.card_open = "gallery", True
        self.app.show_teach(self)
        self.render()
        self.app.status(f"Class gallery: {len(rows)} submission{'s' if len(rows) != 1 else ''} of "
                        f"{len(by)} exercise{'s' if len(by) != 1 else ''}; choose two to compare them side by side")

    def _compare(self) -> None:
        rows = getattr(self, "_rows", [])
        a, b = self.gallery_left.value, self.gallery_right.value
        if a is None or b is None or not rows:
            self.gallery_compare.value = ""
            return
        cols = []
        for k in (a, b):
            ident, author, result, sub, _path, exercise = rows[k]
            crit = "".join(f'<tr class="archistat-criterion {"ok" if c.get("passed") else "no"}"><td class="mark">'
                           f'{"✓" if c.get("passed") else "✗"}</td><td>{html.escape(LABELS.get(c.get("name"), str(c.get("name"))))}'
                           f'</td><td class="against">{html.escape(against_text(c))}</td></tr>'
                           for c in result.get("criteria", []))
            cols.append(f'<div><b>{html.escape(author)}</b> · {html.escape(ident)} · score {int(result.get("score", 0))}'
                        f'{submission_svg(sub, exercise)}<table class="archistat-criteria">{crit}</table></div>')
        note = "" if rows[a][0] == rows[b][0] else "<p class='why'>These are submissions of two different exercises.</p>"
        self.gallery_compare.value = note + f'<div class="archistat-compare">{"".join(cols)}</div>'


def submission_svg(sub, exercise=None) -> str:
    """The submission's drawing (SVG from the one drawing backend, ``lib.teach.gallery``), or ""
    when it cannot be drawn (the metrics beside it still say how it did)."""
    try:
        from lib.teach.gallery import submission_svg as draw
        return draw(sub, exercise)
    except Exception:
        log.exception("drawing a submission")
        return ""

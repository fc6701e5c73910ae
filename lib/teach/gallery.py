"""The class gallery (one static HTML page) and the grades (CSV for an LMS gradebook).

A class folder holds submission documents (``<author>__<exercise>.json``, see
:func:`lib.teach.submission_filename`) and, optionally, the teacher's own exercise files
(anywhere in the folder). Each submission is checked again against its exercise — a shipped one
or one found in the folder — so a grade never rests on the result a student's file claims; when
the exercise is nowhere to be found, the stored result is shown and marked as not re-checked.

The page: per exercise (shipped order, then by id), its brief, a table of every submission best
first (passed, then score, then the earlier submission), a card per submission with its drawing
(SVG from the tool's own scene through :func:`lib.views.draw.to_svg`), author, score and every
criterion with ✓ or ✗ and its value against its target, and a comparison of two submissions side
by side with their metrics (the two best unless asked for others; with JavaScript, tick any two
cards). Every text that comes from a file is escaped. Files that cannot be read are listed with
the reason, never silently dropped.
"""
from __future__ import annotations

import csv
import datetime as _dt
import html
import io
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

from lib.model import DocumentError, Exercise, Submission, load_document

from .catalog import TOOL_ORDER, read_exercise, shipped_exercises
from .checks import check, irregular_outcome, masonry_analysis, precast_casting, structure_check

DRAWING_W_PX = 360
DRAWING_H_PX = 240
MAX_FILES = 5000


@dataclass(frozen=True)
class Entry:
    """One submission of the class: its file, the document, and the result the gallery shows.

    ``result`` is the check's JSON, from checking again when ``rechecked`` (else as stored);
    ``exercise`` is None when no exercise of that id was found.
    """

    path: Path
    submission: Submission
    exercise: Optional[Exercise]
    result: dict
    rechecked: bool
    note: str = ""              # why it was not checked again, when the check itself failed

    @property
    def author(self) -> str:
        return self.submission.author

    @property
    def exercise_id(self) -> str:
        return self.submission.exercise

    @property
    def passed(self) -> bool:
        return bool(self.result.get("passed"))

    @property
    def score(self) -> float:
        return float(self.result.get("score", 0))

    def rank_key(self):
        return (not self.passed, -self.score, _time(self.submission.submitted), self.author.lower())


@dataclass(frozen=True)
class ClassWork:
    """Everything the gallery shows: entries by exercise, the exercises, files not read."""

    entries: tuple[Entry, ...]
    exercises: dict
    unread: tuple[tuple[Path, str], ...]

    def by_exercise(self) -> list[tuple[str, list[Entry]]]:
        """``(exercise id, entries best first)`` in the order of the shipped list, then by id."""
        order = {row[0]: i for i, row in enumerate(shipped_exercises())}
        groups: dict[str, list[Entry]] = {}
        for e in self.entries:
            groups.setdefault(e.exercise_id, []).append(e)
        ids = sorted(groups, key=lambda i: (order.get(i, len(order)), i))
        return [(i, sorted(groups[i], key=Entry.rank_key)) for i in ids]


def _time(iso: str) -> float:
    try:
        t = _dt.datetime.fromisoformat(iso)
    except ValueError:
        return 0.0
    if t.tzinfo is None:
        t = t.replace(tzinfo=_dt.timezone.utc)
    return t.timestamp()


def load_class(class_dir, exercises: Sequence[Exercise] = ()) -> ClassWork:
    """Read a class folder: every submission, checked again against its exercise.

    Parameters
    ----------
    class_dir : path
    exercises : Exercise objects to use besides the shipped ones and those in the folder
        (the folder's and these win over a shipped exercise of the same id).

    Raises
    ------
    ValueError
        ``class_dir`` is not a folder.
    """
    d = Path(class_dir)
    if not d.is_dir():
        raise ValueError(f"{class_dir} is not a folder")
    known: dict[str, Exercise] = {}
    for ident, _title, _tool, path in shipped_exercises():
        known[ident] = read_exercise(path)
    subs: list[tuple[Path, Submission]] = []
    unread: list[tuple[Path, str]] = []
    files = sorted(p for p in d.rglob("*.json") if p.is_file() and not p.name.startswith("."))[:MAX_FILES]
    for path in files:
        try:
            doc = load_document(path.read_bytes())
        except (DocumentError, OSError) as exc:
            unread.append((path, str(exc)))
            continue
        if isinstance(doc, Exercise):
            known[doc.id] = doc
        elif isinstance(doc, Submission):
            subs.append((path, doc))
        else:
            unread.append((path, "not a submission or an exercise"))
    for ex in exercises:
        known[ex.id] = ex
    latest: dict[tuple[str, str], tuple[Path, Submission]] = {}
    for path, s in subs:   # one per author and exercise: the latest submitted
        key = (s.author, s.exercise)
        if key not in latest or _time(s.submitted) >= _time(latest[key][1].submitted):
            latest[key] = (path, s)
    entries = []
    for path, s in sorted(latest.values(), key=lambda ps: str(ps[0])):
        ex = known.get(s.exercise)
        result, again = dict(_plain(s.result)), False
        note = ""
        if ex is not None:
            try:
                result, again = check(ex, s).to_json(), True
            except ValueError as exc:   # another tool's document under this exercise's id
                unread.append((path, str(exc)))
                continue
            except Exception as exc:   # a solver's failure on one file must not take the class's page down
                note = f"it could not be checked again ({type(exc).__name__}: {exc})"
        entries.append(Entry(path, s, ex, result, again, note))
    return ClassWork(tuple(entries), known, tuple(unread))


def _plain(value):
    if hasattr(value, "items"):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


# ---- grades ---------------------------------------------------------------------------------------
def _cell(text: str) -> str:
    """A CSV cell a spreadsheet will not run as a formula (OWASP "CSV injection")."""
    return "'" + text if text[:1] in ("=", "+", "-", "@", "\t", "\r") else text


def grades_csv(class_dir=None, *, entries: Optional[ClassWork] = None) -> str:
    """``author,exercise,passed,score``, one row per author and exercise, sorted by author then exercise.

    Examples
    --------
    >>> import tempfile, datetime
    >>> from lib.teach import shipped, reference_solution, make_submission, write_submission
    >>> d = tempfile.mkdtemp()
    >>> _ = write_submission(make_submission(shipped("S1"), reference_solution("S1"), "ada",
    ...                                      datetime.datetime(2026, 12, 18)), d)
    >>> print(grades_csv(d), end="")
    author,exercise,passed,score
    ada,S1,true,100
    """
    work = entries if entries is not None else load_class(class_dir)
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["author", "exercise", "passed", "score"])
    for e in sorted(work.entries, key=lambda e: (e.author.lower(), e.author, e.exercise_id)):
        score = e.score
        w.writerow([_cell(e.author), _cell(e.exercise_id), "true" if e.passed else "false",
                    int(score) if float(score).is_integer() else round(score, 2)])
    return out.getvalue()


# ---- drawings -------------------------------------------------------------------------------------
def drawing_svg(exercise: Optional[Exercise], document, width_px: int = DRAWING_W_PX,
                height_px: int = DRAWING_H_PX) -> str:
    """The submission's drawing as SVG, from the tool's own scene (what its tab shows).

    Structure: the ground floor coloured by utilisation (red: over capacity); Masonry: the blocks
    with the interface forces; Precast: the first storey's rooms and walls as cast; Irregular:
    the regions the walls make, the walls and the rooms they are read as.
    """
    from lib.views.interaction import ViewTransform
    from lib.views.draw import Text, to_svg
    from lib.model.exercise import tool_of
    tool = tool_of(document)
    if tool == "structure":
        from lib.views import plan as P, plan_scene
        view = P.PlanView(colour="utilisation")
        prims = plan_scene.scene(document, P.PlanResult(check=structure_check(document)), view, wall_px=2.0)
        t = ViewTransform.fit(P.scene_bounds(document, 0, 0.5), width_px, height_px, 8)
    elif tool == "masonry":
        from lib.views import masonry as M
        r = masonry_analysis(document)
        view = M.MasonryView(width_px=width_px, height_px=height_px).fitted(document)
        prims = M.scene(document, None if isinstance(r, Exception) else M.Analysed(analysis=r), view)
        t = M._Pixels
    elif tool == "precast":
        from lib.views import precast as C
        start = exercise.start if exercise is not None else document
        locked = exercise.locked if exercise is not None else ()
        try:
            res = precast_casting(start, document, "outline" in locked)
            shown = res.layout
        except (ValueError, DocumentError):
            res, shown = None, document
        view = C.PrecastView()
        t = ViewTransform.fit(C.view_box(shown, view, 0.3), width_px, height_px, 8)
        prims = C.scene(shown, res, view, scale_px_per_m=t.scale_px_per_m)
    else:
        from lib.views import irregular as I
        o = irregular_outcome(document)
        cs = document.components
        if cs is None and o.raster is not None:   # an image read by the raster synthesis: its rooms
            prims = I.scene(document, o.raster, I.IrregularView(mode="raster"))
        else:
            prims = I.scene(document, None, I.IrregularView(mode="vector"), regions=o.regions)
            for name, poly in o.polygons.items():
                if poly is not None and not poly.is_empty:
                    p = poly.representative_point()
                    prims.append(Text((p.x, p.y), name, size_px=10))
        if cs is not None:
            box = cs.boundary_m
        else:
            polys = [p for p in o.polygons.values() if p is not None and not p.is_empty]
            if polys:
                import shapely
                box = tuple(shapely.total_bounds(polys))
            else:
                box = (0.0, 0.0, 10.0, 10.0)
        t = ViewTransform.fit(box, width_px, height_px, 8)
    svg = to_svg(prims, t, width_px, height_px)
    return svg.replace("<svg ", '<svg role="img" ', 1)


def submission_svg(submission: Submission, exercise: Optional[Exercise] = None, width_px: int = DRAWING_W_PX,
                   height_px: int = DRAWING_H_PX) -> str:
    """A submission's drawing as SVG (:func:`drawing_svg` of its document), its exercise looked up
    among the shipped ones when not given."""
    if exercise is None:
        from .catalog import shipped
        try:
            exercise = shipped(submission.exercise)
        except KeyError:
            exercise = None
    return drawing_svg(exercise, submission.document, width_px, height_px)


# ---- the page -------------------------------------------------------------------------------------
def _e(text) -> str:
    return html.escape(str(text), quote=True)


def _anchor(*parts: str) -> str:
    """An HTML id from free text: letters, digits and dashes, plus a hash so two texts never meet."""
    import hashlib
    raw = "\x1f".join(parts)
    slug = re.sub(r"[^A-Za-z0-9]+", "-", "-".join(parts)).strip("-")[:40] or "x"
    return f"{slug}-{hashlib.sha256(raw.encode()).hexdigest()[:6]}"


def _fmt(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _criteria_rows(result: dict) -> str:
    rows = []
    for c in result.get("criteria", []):
        ok = bool(c.get("passed"))
        rows.append(f'<tr class="{"ok" if ok else "no"}"><td class="mark">{"✓" if ok else "✗"}</td>'
                    f'<td>{_e(c.get("name", ""))}</td><td class="num">{_e(_fmt(c.get("value")))}</td>'
                    f'<td class="num">{_e(_fmt(c.get("target")))}</td></tr>'
                    f'<tr class="say"><td></td><td colspan="3" class="text">{_e(c.get("text", ""))}</td></tr>')
    return ("<table class=\"crit\"><tr><th></th><th>criterion</th><th>value</th><th>target</th></tr>"
            + "".join(rows) + "</table>")


def _card(e: Entry, rank: int, anchor: str, drawing: str, pick: bool = True) -> str:
    badge = "passed" if e.passed else "not yet"
    note = "" if e.rechecked else (f'<p class="warn">The result is the one stored in the file: '
                                   f'{_e(e.note or "the exercise was not found")}.</p>')
    ident = f' id="{anchor}"' if anchor else ""
    return (f'<article class="card {"pass" if e.passed else "fail"}"{ident} data-author="{_e(e.author)}">'
            f'<header><span class="rank">#{rank}</span> <b class="author">{_e(e.author)}</b> '
            f'<span class="score">{_e(_fmt(e.score))}</span> <span class="badge">{badge}</span>'
            + ('<label class="pick"><input type="checkbox" class="cmp"> compare</label>' if pick else "")
            + '</header>'
            f'<div class="drawing">{drawing}</div>'
            f'<p class="meta">submitted {_e(e.submission.submitted)} · {_e(e.path.name)}</p>{note}'
            f'{_criteria_rows(e.result)}</article>')


def _compare_table(a: Entry, b: Entry) -> str:
    names = [c.get("name") for c in a.result.get("criteria", [])]
    names += [c.get("name") for c in b.result.get("criteria", []) if c.get("name") not in names]
    by_a = {c.get("name"): c for c in a.result.get("criteria", [])}
    by_b = {c.get("name"): c for c in b.result.get("criteria", [])}

    def cell(c):
        if c is None:
            return "<td>—</td>"
        ok = bool(c.get("passed"))
        return f'<td class="{"ok" if ok else "no"}">{"✓" if ok else "✗"} {_e(_fmt(c.get("value")))}</td>'
    rows = "".join(f"<tr><td>{_e(n)}</td>{cell(by_a.get(n))}{cell(by_b.get(n))}"
                   f"<td class=\"num\">{_e(_fmt((by_a.get(n) or by_b.get(n) or {}).get('target')))}</td></tr>"
                   for n in names)
    return (f'<table class="crit cmp-table"><tr><th>criterion</th><th>{_e(a.author)}</th><th>{_e(b.author)}</th>'
            f'<th>target</th></tr><tr><td>score</td><td class="num">{_e(_fmt(a.score))}</td>'
            f'<td class="num">{_e(_fmt(b.score))}</td><td class="num">100</td></tr>{rows}</table>')


_CSS = """
body{font-family:system-ui,sans-serif;margin:1.5rem;color:#223;background:#f6f7f9}
h1{font-size:1.5rem;margin:0 0 .3rem} h2{font-size:1.2rem;margin:0 0 .3rem}
section.exercise{background:#fff;border:1px solid #dde;border-radius:8px;padding:1rem;margin:1rem 0}
.brief{max-width:60rem;color:#445}
table{border-collapse:collapse;font-size:.85rem} td,th{padding:.15rem .45rem;text-align:left;vertical-align:top}
table.ranking td,table.ranking th{border-bottom:1px solid #eee}
.cards{display:flex;flex-wrap:wrap;gap:.8rem;margin-top:.8rem}
.card{border:1px solid #ccd;border-radius:6px;padding:.5rem;width:380px;background:#fff}
.card.pass{border-color:#2a9d4a} .card.fail{border-color:#d9a0a0}
.card header{display:flex;gap:.4rem;align-items:baseline;flex-wrap:wrap}
.score{font-weight:bold;font-size:1.1rem} .badge{font-size:.75rem;color:#666} .pick{margin-left:auto;font-size:.75rem}
.meta{font-size:.75rem;color:#777;margin:.2rem 0} .warn{font-size:.8rem;color:#a35a00}
tr.ok .mark,td.ok{color:#1d7a3a} tr.no .mark,td.no{color:#c0392b} .num{text-align:right;white-space:nowrap}
td.text{color:#556;font-size:.78rem;padding-bottom:.35rem}
.compare{display:flex;gap:1rem;flex-wrap:wrap;align-items:flex-start;background:#f0f4fa;padding:.6rem;border-radius:6px}
.compare .card{width:380px}
.unread li{font-size:.85rem}
"""

_JS = """
document.querySelectorAll('section.exercise').forEach(function (sec) {
  var boxes = sec.querySelectorAll('input.cmp'), panel = sec.querySelector('.compare-picked');
  boxes.forEach(function (box) {
    box.addEventListener('change', function () {
      var picked = Array.prototype.filter.call(boxes, function (b) { return b.checked; });
      if (picked.length > 2) { box.checked = false; return; }
      panel.innerHTML = '';
      picked.forEach(function (b) {
        var card = b.closest('article').cloneNode(true);
        card.removeAttribute('id');
        card.querySelector('.pick').remove();
        panel.appendChild(card);
      });
      panel.style.display = picked.length ? 'flex' : 'none';
    });
  });
});
"""


def gallery_html(class_dir=None, *, entries: Optional[ClassWork] = None,
                 compare: Optional[dict] = None, title: str = "Class gallery", script: bool = True) -> str:
    """The class gallery as one self-contained HTML page.

    Parameters
    ----------
    class_dir : path
        The class folder (ignored when ``entries`` is given).
    entries : ClassWork, optional
        What :func:`load_class` returned, to read the folder once for the page and the grades.
    compare : dict, optional
        ``{exercise id: (author, author)}``: the two submissions shown side by side in that
        exercise's comparison (default: the two best).
    title : str
    script : bool
        Include the small script that compares any two ticked cards (an ipywidgets HTML widget
        does not run scripts: the app passes ``compare`` instead).

    Returns
    -------
    str
        HTML; every text from the files is escaped.
    """
    work = entries if entries is not None else load_class(class_dir)
    compare = compare or {}
    where = str(class_dir) if class_dir is not None else ""
    parts = [f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{_e(title)}</title>"
             f"<style>{_CSS}</style></head><body><h1>{_e(title)}</h1>"]
    groups = work.by_exercise()
    n = len(work.entries)
    parts.append(f"<p>{n} submission{'s' if n != 1 else ''} for {len(groups)} exercise"
                 f"{'s' if len(groups) != 1 else ''}{(' in ' + _e(where)) if where else ''}. "
                 "Best first: passed, then score, then the earlier submission.</p>")
    if groups:
        parts.append("<nav><ul>" + "".join(
            f'<li><a href="#{_anchor("ex", i)}">{_e(i)} {_e(work.exercises[i].title) if i in work.exercises else ""}'
            f"</a> ({len(es)})</li>" for i, es in groups) + "</ul></nav>")
    for ident, es in groups:
        ex = work.exercises.get(ident)
        head = f"{_e(ident)} · {_e(ex.title)} <small>({_e(ex.tool)})</small>" if ex else f"{_e(ident)}"
        parts.append(f'<section class="exercise" id="{_anchor("ex", ident)}"><h2>{head}</h2>')
        if ex is not None:
            parts.append(f'<p class="brief">{_e(ex.brief)}</p>')
        else:
            parts.append('<p class="warn">This exercise was not found (not shipped, no exercise file in the class '
                         'folder): results are as stored in the submissions.</p>')
        anchors = {e.path: _anchor("sub", ident, e.author, e.path.name) for e in es}
        passed = sum(e.passed for e in es)
        parts.append(f"<p>{passed} of {len(es)} passed.</p><table class=\"ranking\"><tr><th>#</th><th>author</th>"
                     "<th>score</th><th>passed</th><th>submitted</th></tr>")
        for k, e in enumerate(es, 1):
            parts.append(f'<tr><td>{k}</td><td><a href="#{anchors[e.path]}">{_e(e.author)}</a></td>'
                         f'<td class="num">{_e(_fmt(e.score))}</td><td>{"✓" if e.passed else "✗"}</td>'
                         f"<td>{_e(e.submission.submitted)}</td></tr>")
        parts.append("</table>")
        drawings = {}
        for e in es:
            try:
                drawings[e.path] = drawing_svg(ex, e.submission.document)
            except Exception as exc:   # a drawing must not take the page down; say what happened
                drawings[e.path] = f'<p class="warn">No drawing: {_e(type(exc).__name__)}: {_e(exc)}</p>'
        pair = compare.get(ident)
        chosen = [e for e in es if pair and e.author in pair][:2] if pair else es[:2]
        if len(chosen) == 2:
            a, b = chosen
            parts.append(f"<h3>Side by side: {_e(a.author)} and {_e(b.author)}</h3>"
                         f'<div class="compare">{_card(a, es.index(a) + 1, "", drawings[a.path], False)}'
                         f'{_card(b, es.index(b) + 1, "", drawings[b.path], False)}{_compare_table(a, b)}</div>')
        if script:
            parts.append('<div class="compare compare-picked" style="display:none"></div>')
        parts.append('<div class="cards">')
        for k, e in enumerate(es, 1):
            parts.append(_card(e, k, anchors[e.path], drawings[e.path]))
        parts.append("</div></section>")
    if work.unread:
        parts.append('<section class="exercise unread"><h2>Files not read</h2><ul>' + "".join(
            f"<li>{_e(p.name)}: {_e(why)}</li>" for p, why in work.unread) + "</ul></section>")
    if script:
        parts.append(f"<script>{_JS}</script>")
    parts.append("</body></html>")
    return "\n".join(parts)

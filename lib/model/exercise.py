"""The ``Exercise`` and ``Submission`` documents: a task set on one tool, and a student's answer to it.

An exercise gives a start document for one tool, the goals the student's version must meet
and the parts of the start that must not change. JSON::

    {"schema": 1, "type": "exercise", "id": "S1", "tool": "structure", "title": "…",
     "brief": "…", "start": <the tool's document>, "goals": {"stable": true, "max_added_columns": 3},
     "locked": ["boundary", "materials"], "hints": ["…", "…"]}

``tool`` and the start's document type go together: ``structure`` a building, ``masonry`` an
assembly, ``precast`` a layout, ``irregular`` an irregular document. Goals and locked parts
per tool (:data:`GOALS`, :data:`LOCKS`):

=========  ======================================================  ==========================
tool       goals                                                   locked parts
=========  ======================================================  ==========================
structure  ``stable``, ``rules`` (true/false), ``max_added_columns``,  ``boundary``, ``projections``,
           ``max_added_beams`` (whole numbers)                     ``rooms``, ``stairs``, ``voids``,
                                                                   ``openings``, ``materials``
masonry    ``stands`` (true/false), ``max_weight_kN`` (kN)          ``supports``, ``blocks``
precast    ``max_cut_panels`` (whole number), ``max_area_error``    ``outline``, ``rooms``
           (a fraction, 0.1 is 10 %), ``connections`` (true/false)
irregular  ``max_topology_error`` (whole number),                   ``program``
           ``max_area_error`` (a fraction)
=========  ======================================================  ==========================

A true/false goal asks for that verdict (``"stands": false`` asks for a model that falls).
What each goal and lock means, measured how, is :mod:`lib.teach`'s business; this module
reads and writes the documents strictly, like every other one.

A submission is what Submit writes: the student's document with the check's result. JSON::

    {"schema": 1, "type": "submission", "exercise": "S1", "author": "ada",
     "document": <the tool's document>, "result": <the check's JSON>,
     "submitted": "2026-12-18T20:15:00+00:00"}

``result`` is kept as written (``lib.teach`` checks it again where the exercise is at hand);
here it is only read as an object with ``passed``, ``score`` and ``criteria``.
"""
from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

from ._document import Document
from ._read import (DocumentError, Fields, boolean, dump_json, identifier, list_of, nonnegative, nonnegative_int,
                    number, positive, string)
from ._sub import sub_document
from .assembly import Assembly
from .building import Building
from .irregular import IrregularDocument
from .layout import Layout

#: Each tool's document class (the class of an exercise's ``start`` and a submission's ``document``).
TOOL_DOCUMENTS = {"structure": Building, "masonry": Assembly, "precast": Layout, "irregular": IrregularDocument}
#: Each tool's document ``type`` name.
TOOL_DOCUMENT_TYPES = {"structure": "building", "masonry": "assembly", "precast": "layout",
                       "irregular": "irregular"}
TOOLS = tuple(TOOL_DOCUMENTS)

_BOOL, _COUNT, _FRACTION, _KN = "true or false", "a whole number", "a fraction", "kN"
#: The goals of each tool, in the order criteria are listed, with the kind of value each takes.
GOALS: dict[str, dict[str, str]] = {
    "structure": {"stable": _BOOL, "rules": _BOOL, "max_added_columns": _COUNT, "max_added_beams": _COUNT},
    "masonry": {"stands": _BOOL, "max_weight_kN": _KN},
    "precast": {"max_cut_panels": _COUNT, "max_area_error": _FRACTION, "connections": _BOOL},
    "irregular": {"max_topology_error": _COUNT, "max_area_error": _FRACTION},
}
#: The parts of each tool's document an exercise can lock, in the order criteria are listed.
LOCKS: dict[str, tuple[str, ...]] = {
    "structure": ("boundary", "projections", "rooms", "stairs", "voids", "openings", "materials"),
    "masonry": ("supports", "blocks"),
    "precast": ("outline", "rooms"),
    "irregular": ("program",),
}
MAX_HINTS = 20
MAX_TEXT = 20000


def _text(limit: int = MAX_TEXT):
    def read(value: Any, path: str) -> str:
        value = string(value, path)
        if len(value) > limit:
            raise DocumentError(path, f"expected at most {limit} characters, got {len(value)}")
        return value
    return read


def _goal_value(kind: str):
    def read(value: Any, path: str):
        if kind == _BOOL:
            return boolean(value, path)
        if kind == _COUNT:
            return nonnegative_int(value, path)
        if kind == _KN:
            return positive(value, path)
        return nonnegative(value, path)
    return read


def _goals(tool: str):
    allowed = GOALS[tool]

    def read(value: Any, path: str) -> Mapping[str, Any]:
        f = Fields(value, path, "the goals (an object)")
        out = {}
        for key in value:
            if key not in allowed:
                raise DocumentError(f.sub(key), f"{tool} exercises have no goal {key!r} "
                                    f"(goals: {', '.join(allowed)})")
        for key, kind in allowed.items():
            v = f.get(key, _goal_value(kind), None)
            if v is not None:
                out[key] = v
        f.done()
        if not out:
            raise DocumentError(path, f"expected at least one goal (goals: {', '.join(allowed)})")
        return MappingProxyType(out)
    return read


def _locked(tool: str):
    allowed = LOCKS[tool]

    def read(value: Any, path: str) -> tuple[str, ...]:
        names = list_of(string)(value, path)
        for i, name in enumerate(names):
            if name not in allowed:
                raise DocumentError(f"{path}[{i}]", f"{tool} exercises cannot lock {name!r} "
                                    f"(parts: {', '.join(allowed)})")
            if name in names[:i]:
                raise DocumentError(f"{path}[{i}]", f"{name!r} is locked twice")
        return tuple(n for n in allowed if n in names)   # the documented order, whatever the file's
    return read


def _tool_document(tool: str):
    cls = TOOL_DOCUMENTS[tool]
    kind = TOOL_DOCUMENT_TYPES[tool]

    def read(value: Any, path: str):
        if isinstance(value, dict) and isinstance(value.get("type"), str) and value["type"] not in (kind, "precast-layout"):
            other = value["type"][:40]
            raise DocumentError(f"{path}.type", f"a {tool} exercise starts from a {kind} document, got "
                                f"{'an' if other[:1] in 'aeiou' else 'a'} {other} document")
        return sub_document(cls.from_dict)(value, path)
    return read


def _frozen_goals(goals: Mapping[str, Any]) -> Mapping[str, Any]:
    return goals if isinstance(goals, MappingProxyType) else MappingProxyType(dict(goals))


@dataclass(frozen=True)
class Exercise(Document, type_name="exercise"):
    """A task on one tool: a start document, goals, locked parts, hints (see the module docstring).

    Parameters
    ----------
    id : str
        Short and stable (``"S1"``); submissions refer to it.
    tool : str
        ``"structure"``, ``"precast"``, ``"masonry"`` or ``"irregular"``.
    title, brief : str
        What the student reads: a title and a few sentences on what to do and why it matters.
    start : Building, Layout, Assembly or IrregularDocument
        The tool's document the student starts from.
    goals : mapping
        Goal name → target (:data:`GOALS`); read-only.
    locked : tuple of str
        Parts that must stay as in ``start`` (:data:`LOCKS`), in the documented order.
    hints : tuple of str
        Revealed one at a time.
    """

    id: str
    tool: str
    title: str
    brief: str
    start: Any
    goals: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    locked: tuple[str, ...] = ()
    hints: tuple[str, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "goals", _frozen_goals(self.goals))
        object.__setattr__(self, "locked", tuple(self.locked))
        object.__setattr__(self, "hints", tuple(self.hints))

    def __hash__(self) -> int:   # the goals are a read-only mapping, which has no hash of its own
        return hash((self.id, self.tool, self.title, self.brief, self.start, tuple(sorted(self.goals.items())),
                     self.locked, self.hints))

    @property
    def __data__(self) -> dict:
        return {"id": self.id, "tool": self.tool, "title": self.title, "brief": self.brief,
                "start": self.start.to_dict(), "goals": dict(self.goals), "locked": list(self.locked),
                "hints": list(self.hints)}

    @classmethod
    def __from_data__(cls, f: Fields) -> "Exercise":
        ident = f.get("id", identifier)
        tool = f.get("tool", _tool)   # read before the start document, whose type it decides
        return cls(id=ident, tool=tool, title=f.get("title", _text(200), ""), brief=f.get("brief", _text(), ""),
                   start=f.get("start", _tool_document(tool)), goals=f.get("goals", _goals(tool)),
                   locked=f.get("locked", _locked(tool), ()),
                   hints=f.get("hints", list_of(_text(2000), max_len=MAX_HINTS), ()))

    def validated(self) -> "Exercise":
        """The same exercise read back from its JSON (every document check run); raises DocumentError."""
        return Exercise.from_dict(self.to_dict())


def _tool(value: Any, path: str) -> str:
    value = string(value, path)
    if value not in TOOLS:
        raise DocumentError(path, f"expected one of {', '.join(TOOLS)}, got {value[:40]!r}")
    return value


def tool_of(document) -> str:
    """The tool whose document ``document`` is (``"structure"`` for a Building, …)."""
    for tool, cls in TOOL_DOCUMENTS.items():
        if isinstance(document, cls):
            return tool
    raise ValueError(f"{type(document).__name__} is not the document of any tool "
                     f"(expected a Building, Layout, Assembly or IrregularDocument)")


def _any_tool_document(value: Any, path: str):
    if not isinstance(value, dict):
        raise DocumentError(path, "expected the tool's document (an object)")
    kind = value.get("type")
    by_type = {"building": Building, "assembly": Assembly, "layout": Layout, "precast-layout": Layout,
               "irregular": IrregularDocument}
    if kind is None:
        kind = "building" if "levels" in value else "assembly" if "blocks" in value else "layout" \
            if "outline_m" in value else None
    if kind not in by_type:
        raise DocumentError(f"{path}.type", "expected a building, assembly, layout or irregular document, got "
                            f"{'no type' if kind is None else repr(str(kind)[:40])}")
    return sub_document(by_type[kind].from_dict)(value, path)


def _iso_time(value: Any, path: str) -> str:
    value = string(value, path)
    try:
        _dt.datetime.fromisoformat(value)
    except ValueError:
        raise DocumentError(path, f"expected an ISO 8601 time such as 2026-12-18T20:15:00+00:00, "
                            f"got {value[:40]!r}") from None
    return value


def _result(value: Any, path: str) -> Mapping[str, Any]:
    f = Fields(value, path, "the check's result (an object)")
    f.get("passed", boolean)
    score = f.get("score", number)
    if not 0 <= score <= 100:
        raise DocumentError(f.sub("score"), f"expected a score from 0 to 100, got {score:g}")
    crits = f.get("criteria", list_of(lambda v, p: Fields(v, p, "a criterion (an object)").data))
    for i, c in enumerate(crits):
        cf = Fields(c, f"{f.sub('criteria')}[{i}]", "a criterion (an object)")
        cf.get("name", identifier)
        cf.get("passed", boolean)
        cf.get("text", _text(2000), "")
        cf.get("value", lambda v, p: v, None)
        cf.get("target", lambda v, p: v, None)
        cf.done()
    f.get("exercise", string, None)
    f.get("seconds", nonnegative, None)
    f.done()
    return MappingProxyType(dict(value))


def _plain(value):
    """A result mapping as plain JSON data (read-only views become dicts and lists)."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


@dataclass(frozen=True)
class Submission(Document, type_name="submission"):
    """A student's answer: their document and the check's result when they submitted it.

    Parameters
    ----------
    exercise : str
        The exercise's id.
    author : str
        Who submitted (the hub user name, or what the student typed).
    document : Building, Layout, Assembly or IrregularDocument
        The student's document.
    result : mapping
        The check's JSON (``lib.teach.CheckResult.to_json()``), read-only.
    submitted : str
        ISO 8601 time.
    """

    exercise: str
    author: str
    document: Any
    result: Mapping[str, Any]
    submitted: str

    def __post_init__(self):
        if not isinstance(self.result, MappingProxyType):
            object.__setattr__(self, "result", MappingProxyType(dict(self.result)))

    def __hash__(self) -> int:   # the result is a read-only mapping of JSON data, hashed by what it says
        return hash((self.exercise, self.author, self.document, self.submitted,
                     dump_json(_plain(self.result))))

    @property
    def tool(self) -> str:
        return tool_of(self.document)

    @property
    def __data__(self) -> dict:
        return {"exercise": self.exercise, "author": self.author, "document": self.document.to_dict(),
                "result": _plain(self.result), "submitted": self.submitted}

    @classmethod
    def __from_data__(cls, f: Fields) -> "Submission":
        return cls(exercise=f.get("exercise", identifier), author=f.get("author", _text(200)),
                   document=f.get("document", _any_tool_document), result=f.get("result", _result),
                   submitted=f.get("submitted", _iso_time))

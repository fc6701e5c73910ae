"""The ``Project`` document: every tool's current document in one file (the header's Save).

JSON::

    {"schema": 1, "type": "project", "building": {...} | null, "program": {...} | null,
     "layout": {...} | null, "assembly": {...} | null, "irregular": {...} | null}

Any part may be missing or null (that tool keeps what it has when the project is opened). Each
part is read as strictly as the document on its own, and its errors name the path from the top
of the file, e.g. ``building.levels[0].rooms[2].rect``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from ._document import Document
from ._read import Fields, string
from ._sub import sub_document
from .assembly import Assembly
from .building import Building
from .irregular import IrregularDocument
from .layout import Layout
from .program import Program

#: The project's keys, in file order, with the document class of each part.
PART_TYPES = {"building": Building, "program": Program, "layout": Layout, "assembly": Assembly,
              "irregular": IrregularDocument}


@dataclass(frozen=True)
class Project(Document, type_name="project"):
    """One document per tool; ``None`` where a tool has nothing to keep."""

    building: Optional[Building] = None
    program: Optional[Program] = None
    layout: Optional[Layout] = None
    assembly: Optional[Assembly] = None
    irregular: Optional[IrregularDocument] = None
    name: str = ""

    @classmethod
    def of(cls, parts: dict, name: str = "") -> "Project":
        """A project from ``{key: document}``; unknown keys or wrong types raise ``ValueError``."""
        for key, doc in parts.items():
            if key not in PART_TYPES:
                raise ValueError(f"a project has no part {key!r} (parts: {', '.join(PART_TYPES)})")
            if doc is not None and not isinstance(doc, PART_TYPES[key]):
                raise ValueError(f"the project's {key} must be a {PART_TYPES[key].__name__}, "
                                 f"got a {type(doc).__name__}")
        return cls(**parts, name=name)

    def parts(self) -> dict[str, Any]:
        """The parts that are present, ``{key: document}``."""
        return {k: getattr(self, k) for k in PART_TYPES if getattr(self, k) is not None}

    @property
    def __data__(self) -> dict:
        out: dict[str, Any] = {"name": self.name}
        for k in PART_TYPES:
            doc = getattr(self, k)
            out[k] = doc.to_dict() if doc is not None else None
        return out

    @classmethod
    def __from_data__(cls, f: Fields) -> "Project":
        parts = {k: f.get(k, sub_document(t.from_dict), None) for k, t in PART_TYPES.items()}
        return cls(**parts, name=f.get("name", string, ""))


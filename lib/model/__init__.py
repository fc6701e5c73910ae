"""Archistat's documents: plain frozen dataclasses with strict JSON I/O.

>>> from lib.model import Building
>>> b = Building.from_json('{"schema": 1, "levels": [{"id": "L0", "height_m": 3, "boundary": [0, 0, 10, 8]}]}')
>>> b.levels[0].boundary
(0.0, 0.0, 10.0, 8.0)
"""
from ._document import Document
from ._read import MAX_DOCUMENT_BYTES, SCHEMA_VERSION, DocumentError, dump_json, parse_json
from .assembly import Assembly, Block, Cable, CableEnd
from .building import (MATERIAL_PRESETS, Beam, Building, Column, Level, Materials, Opening, Projection, Room, Stair, Void,
                       apply_preset, materials_preset)
from .components import Component, ComponentSet
from .exercise import Exercise, Submission
from .irregular import IrregularDocument
from .layout import Layout, PlacedRoom
from .program import Program, ProgramRoom, Weights
from .project import PART_TYPES, Project

#: ``"type"`` of each document → its class; ``"precast-layout"`` is the Precast result JSON.
DOCUMENT_TYPES = {"building": Building, "program": Program, "assembly": Assembly, "layout": Layout,
                  "precast-layout": Layout, "components": ComponentSet, "irregular": IrregularDocument,
                  "project": Project, "exercise": Exercise, "submission": Submission}
#: The type name of each document class (as pages list them in ``document_types``).
TYPE_NAMES = {cls: cls.type_name for cls in (Building, Program, Assembly, Layout, ComponentSet, IrregularDocument,
                                             Project, Exercise, Submission)}


def document_type(doc) -> str:
    """The ``"type"`` name of a document object (``"building"``, ``"layout"``, …)."""
    if isinstance(doc, Document):
        return doc.type_name
    raise ValueError(f"{type(doc).__name__} is not an Archistat document")


def _infer_type(data: dict) -> str:
    """The type of a document written before documents carried one (by its keys)."""
    if "levels" in data:
        return "building"
    if "blocks" in data:
        return "assembly"
    if "components" in data and "boundary_m" in data:
        return "components"
    if "program" in data and "rooms" in data:
        return "layout"
    return "program"


def load_document(text):
    """Parse any Archistat document, dispatching on its ``type`` (or, without one, its keys).

    Raises
    ------
    DocumentError
        For every bad input, with the field path and a plain sentence; nothing else.
    """
    data = parse_json(text)
    if not isinstance(data, dict):
        raise DocumentError("", "expected an Archistat document (a JSON object), got "
                            f"{'a list' if isinstance(data, list) else 'a single value'}")
    kind = data.get("type")
    if kind is None:
        kind = _infer_type(data)
    if not isinstance(kind, str):
        raise DocumentError("type", f"expected the document type as a string, got "
                            f"{'a list' if isinstance(kind, list) else 'an object' if isinstance(kind, dict) else repr(kind)}")
    cls = DOCUMENT_TYPES.get(kind)
    if cls is None:
        names = ", ".join(k for k in DOCUMENT_TYPES if k != "precast-layout")
        raise DocumentError("type", f"expected one of {names}, got {kind[:40]!r}")
    return cls.from_dict(data)


__all__ = ["Assembly", "Beam", "Block", "Building", "Column", "Cable", "CableEnd", "Component", "ComponentSet",
           "DOCUMENT_TYPES", "Document", "DocumentError", "Exercise", "IrregularDocument", "Layout", "Level", "MATERIAL_PRESETS",
           "MAX_DOCUMENT_BYTES", "Materials", "Opening", "PART_TYPES", "PlacedRoom", "Program", "ProgramRoom",
           "Project", "Projection", "Room", "SCHEMA_VERSION", "Stair", "Submission", "Void", "Weights", "apply_preset",
           "document_type", "dump_json", "load_document", "materials_preset", "parse_json"]

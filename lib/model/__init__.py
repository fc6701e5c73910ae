"""Archistat's documents: plain frozen dataclasses with strict JSON I/O.

>>> from lib.model import Building
>>> b = Building.from_json('{"schema": 1, "levels": [{"id": "L0", "height_m": 3, "boundary": [0, 0, 10, 8]}]}')
>>> b.levels[0].boundary
(0.0, 0.0, 10.0, 8.0)
"""
from ._read import MAX_DOCUMENT_BYTES, SCHEMA_VERSION, DocumentError, dump_json, parse_json
from .assembly import Assembly, Block, Cable, CableEnd
from .building import (MATERIAL_PRESETS, Beam, Building, Column, Level, Materials, Opening, Projection, Room, Stair, Void,
                       apply_preset, materials_preset)
from .program import Program, ProgramRoom, Weights


def load_document(text):
    """Parse any Archistat document, dispatching on its ``type`` (or its keys)."""
    data = parse_json(text)
    kind = data.get("type") if isinstance(data, dict) else None
    if kind is None and isinstance(data, dict):
        kind = "building" if "levels" in data else "assembly" if "blocks" in data else "program"
    cls = {"building": Building, "program": Program, "assembly": Assembly}.get(kind)
    if cls is None:
        raise DocumentError("type", f"expected building, program or assembly, got {kind!r}")
    return cls.from_dict(data)


__all__ = ["Assembly", "Beam", "Block", "Building", "Column", "Cable", "CableEnd", "DocumentError", "Level", "MATERIAL_PRESETS",
           "MAX_DOCUMENT_BYTES", "Materials", "Opening", "Program", "ProgramRoom", "Projection", "Room",
           "SCHEMA_VERSION", "Stair", "Void", "Weights", "apply_preset", "dump_json", "load_document",
           "materials_preset", "parse_json"]

"""Exchange formats: DXF for CAD, IFC4 for BIM, a panel schedule CSV for the precast plant.

Pure functions: a document (and optionally a solver result) in, the file's bytes out.

>>> from lib.model import Building
>>> b = Building.from_json('{"schema": 1, "levels": [{"id": "L0", "height_m": 3, "boundary": [0, 0, 8, 5]}]}')
>>> formats_for(b)
('dxf', 'ifc')
>>> export(b, "dxf")[:8]
b'  0\\nSECT'
>>> export(b, "csv")
Traceback (most recent call last):
...
ValueError: a building can be exported as DXF or IFC, not as CSV

Which document takes which format:

=====================================  ==================  ============================
document                               formats             what is written
=====================================  ==================  ============================
``Building``                           dxf, ifc            plan drawing; BIM model
precast ``Layout`` (``casting=``)      dxf, ifc, csv       rooms, wall layers, panels;
                                                           BIM model of the rooms;
                                                           panel schedule
``CastingResult``, ``LayoutResult``    dxf, ifc, csv       the same, for its layout
irregular ``RasterResult``,            dxf                 room polygons and names
``RasterLayout``, ``VectorResult``
``IrregularDocument`` (``result=``)    dxf                 rooms of ``result``, else the
                                                           wall components and outline
``Assembly``                           dxf                 blocks as meshes
``Project``                            its parts' formats  building for DXF/IFC (else
                                                           layout, irregular, assembly
                                                           for DXF); layout for CSV;
                                                           ``part=`` picks another
=====================================  ==================  ============================
"""
from __future__ import annotations

from typing import Any

FORMATS = ("dxf", "ifc", "csv")
MIME = {"dxf": "image/vnd.dxf", "ifc": "application/x-step", "csv": "text/csv"}
EXTENSIONS = {"dxf": ".dxf", "ifc": ".ifc", "csv": ".csv"}
PROJECT_PARTS = ("building", "program", "layout", "assembly", "irregular")


def _kind(document: Any) -> str:
    """The document's kind, by class name, so that moved classes keep working."""
    if isinstance(document, dict) and document.get("type") == "project":
        return "project"
    name = type(document).__name__
    kinds = {"Building": "building", "Layout": "layout", "CastingResult": "casting", "LayoutResult": "layout-result",
             "RasterResult": "raster", "RasterLayout": "raster-layout", "VectorResult": "vector",
             "IrregularDocument": "irregular", "Assembly": "assembly", "Project": "project", "Program": "program",
             "ComponentSet": "components"}
    return kinds.get(name, "unknown")


_FORMATS = {"building": ("dxf", "ifc"), "layout": ("dxf", "ifc", "csv"), "casting": ("dxf", "ifc", "csv"),
            "layout-result": ("dxf", "ifc", "csv"), "raster": ("dxf",), "raster-layout": ("dxf",), "vector": ("dxf",),
            "irregular": ("dxf",), "components": ("dxf",), "assembly": ("dxf",), "program": ()}
_NAMES = {"building": "a building", "layout": "a precast layout", "casting": "a casting result",
          "layout-result": "a precast layout result", "raster": "an irregular raster result",
          "raster-layout": "an irregular raster layout", "vector": "an irregular vector result",
          "irregular": "an irregular document", "components": "a set of wall components", "assembly": "a masonry assembly",
          "program": "a room program", "project": "this project", "unknown": "this object"}


def _project_parts(project) -> dict:
    if isinstance(project, dict):
        return {k: project.get(k) for k in PROJECT_PARTS}
    return {k: getattr(project, k, None) for k in PROJECT_PARTS}


def formats_for(document: Any) -> tuple[str, ...]:
    """The exchange formats ``document`` can be exported as, among ``"dxf"``, ``"ifc"``, ``"csv"``."""
    kind = _kind(document)
    if kind == "project":
        got = set()
        for part in _project_parts(document).values():
            if part is not None:
                got.update(formats_for(part))
        return tuple(f for f in FORMATS if f in got)
    if kind == "irregular" and getattr(document, "components", None) is None:
        return ()
    return _FORMATS.get(kind, ())


def _say_formats(formats) -> str:
    names = [f.upper() for f in formats]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]


def refusal(document: Any, fmt: str) -> str:
    """The plain sentence for a document that cannot take ``fmt``."""
    can = formats_for(document)
    what = _NAMES[_kind(document)]
    if not can:
        hint = ""
        if _kind(document) == "program":
            hint = " (lay it out in the Precast tab first, then export the layout)"
        elif _kind(document) == "irregular":
            hint = " (it holds no wall components or result yet)"
        return f"{what} has nothing to export as DXF, IFC or CSV{hint}"
    return f"{what} can be exported as {_say_formats(can)}, not as {str(fmt).upper()}"


def export(document: Any, fmt: str, **options) -> bytes:
    """The file of ``document`` in format ``fmt`` (``"dxf"``, ``"ifc"`` or ``"csv"``), as bytes.

    Parameters
    ----------
    document
        A ``Building``, precast ``Layout``, ``CastingResult``, ``LayoutResult``, irregular
        ``RasterResult`` / ``RasterLayout`` / ``VectorResult`` / ``IrregularDocument``, an
        ``Assembly``, or a ``Project`` (object, or its JSON dict with parts read).
    fmt : str
    **options
        ``casting`` (a ``CastingResult`` for a ``Layout``: the casting to draw and schedule;
        default: the layout cast with its walls kept in place), ``storey_height_m`` (IFC of a
        layout; default 3.0), ``structure`` (bool, DXF of
        a Building: draw the structural grid; default True), ``level`` (DXF of a Building: the
        id of the one level to write), ``result`` (an irregular result
        for an ``IrregularDocument``), ``part`` (a Project's part to export).

    Raises
    ------
    ValueError
        ``document`` cannot take ``fmt``: the message names the formats it can take.
    """
    fmt = str(fmt).lower().lstrip(".")
    kind = _kind(document)
    if fmt not in formats_for(document):
        raise ValueError(refusal(document, fmt))
    if kind == "project":
        parts = _project_parts(document)
        part = options.pop("part", None)
        if part is not None:
            if part not in PROJECT_PARTS or parts.get(part) is None:
                present = [k for k in PROJECT_PARTS if parts.get(k) is not None]
                raise ValueError(f"this project has no {part!r} part; it has {', '.join(present) or 'no parts'}")
            return export(parts[part], fmt, **options)
        order = {"dxf": ("building", "layout", "irregular", "assembly"), "ifc": ("building",), "csv": ("layout",)}[fmt]
        for key in order:
            if parts.get(key) is not None and fmt in formats_for(parts[key]):
                return export(parts[key], fmt, **options)
        raise ValueError(refusal(document, fmt))
    if kind == "building":
        if fmt == "dxf":
            from .dxf import building_dxf
            return building_dxf(document, structure=options.get("structure", True), level=options.get("level"))
        from .ifc import building_ifc
        return building_ifc(document)
    if kind in ("layout", "casting", "layout-result"):
        layout, casting = _layout_and_casting(document, options.get("casting"))
        if fmt == "dxf":
            from .dxf import layout_dxf
            return layout_dxf(layout, casting)
        if fmt == "ifc":
            from .ifc import building_ifc
            return building_ifc(layout_building(layout, casting, options.get("storey_height_m", 3.0)))
        from .schedule import panel_schedule_csv
        return panel_schedule_csv(layout, casting)
    if kind in ("raster", "raster-layout", "vector", "irregular", "components"):
        from .dxf import irregular_dxf
        return irregular_dxf(*_irregular_parts(document, options.get("result")))
    if kind == "assembly":
        from .dxf import assembly_dxf
        return assembly_dxf(document)
    raise ValueError(refusal(document, fmt))


def layout_building(layout, casting=None, storey_height_m: float = 3.0):
    """A precast layout as a Building for the BIM model: its rooms, stairs, and the casting's
    doors and windows, with the program's wall thickness (m).

    The conversion is the Precast tool's own (``layout_to_building``): the outline becomes
    the boundary, so the model's outer wall faces lie on the outline, where the precast
    drawing centres its outer walls; inner walls are centred on the room sides in both.
    """
    from dataclasses import replace
    from lib.solvers.precast.layout import layout_to_building
    from .panels import casting_of
    casting = casting_of(layout, casting)
    b = layout_to_building(casting.layout, storey_height_m, openings=casting.openings_optimized)
    return replace(b, materials=replace(b.materials, wall_thickness_m=casting.layout.program.wall_thickness_m))


def filename_for(document: Any, fmt: str) -> str:
    """A download name for ``document`` in ``fmt``: its name in lower case with dashes.

    >>> from lib.model import Building
    >>> filename_for(Building.from_json('{"schema": 1, "name": "Two-storey house", "levels": '
    ...              '[{"id": "L0", "height_m": 3, "boundary": [0, 0, 8, 5]}]}'), "csv")
    'two-storey-house.csv'
    """
    import re
    name = getattr(document, "name", "") or ""
    if not name and _kind(document) in ("layout", "casting", "layout-result"):
        layout = document if _kind(document) == "layout" else document.layout
        name = layout.program.name
    if not isinstance(name, str):
        name = ""
    slug = re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")[:60] or _kind(document).replace("unknown", "document")
    return slug + EXTENSIONS.get(str(fmt).lower(), "." + str(fmt).lower())


def _layout_and_casting(document, casting):
    kind = _kind(document)
    if kind == "casting":
        return document.layout, document
    if kind == "layout-result":
        return document.layout, casting if casting is not None else document.casting
    return document, casting


def _irregular_parts(document, result):
    """(rooms, components, boundary) of an irregular result or document, in metres, y to
    the north (raster polygons are already: ``regions.pixel_to_metres`` turns image rows
    upward from the image's bottom edge)."""
    kind = _kind(document)
    components = boundary = None
    if kind == "irregular":
        components = document.components
        document, kind = (result, _kind(result)) if result is not None else (None, None)
    elif kind == "components":
        components, document, kind = document, None, None
    rooms = []
    if kind == "raster":
        document, kind = document.best, "raster-layout"
    if kind == "raster-layout" and document is not None:
        rooms = [(r.name, r.polygon, r.area_m2) for r in document.rooms]
    elif kind == "vector":
        rooms = [(r.name, r.polygon, r.area_m2) for r in document.rooms]
        components = document.components
    if components is not None:
        boundary = components.boundary_m
    return rooms, components, boundary


__all__ = ["EXTENSIONS", "FORMATS", "MIME", "export", "filename_for", "formats_for", "refusal"]

"""``python -m lib.exchange {dxf,ifc,csv} INPUT.json -o OUT``: write a document's exchange file.

INPUT is any Archistat document: a building, a precast layout (as the Precast tool or its
``layout`` verb writes it), an assembly, a set of wall components, or a project file of the
app. Exit status 0 on success, 2 when the input cannot be read or cannot take the format
(one line on stderr says why and which formats it can take).
"""
from __future__ import annotations

import argparse
import os
import sys

from lib.model import DocumentError, parse_json

from . import EXTENSIONS, FORMATS, export, formats_for, refusal


class InputError(Exception):
    """Input the command cannot use; its message is one plain line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        raise InputError(message)


def read_document(text, where: str = "the input"):
    """A document (or a project's parts as a dict) from JSON text; ``DocumentError`` on bad input."""
    data = parse_json(text)
    return document_from_dict(data)


def _layout_from_dict(data):
    from lib.solvers.precast.layout import Layout
    return Layout.from_dict(data)


def _irregular_from_dict(data):
    try:
        from lib.model.irregular import IrregularDocument
    except ImportError:
        IrregularDocument = None
    if IrregularDocument is not None:
        return IrregularDocument.from_dict(data)
    components = data.get("components") if isinstance(data, dict) else None
    if components is None:
        raise DocumentError("components", "this irregular document holds no wall components to export")
    from lib.solvers.irregular.vector import ComponentSet
    try:
        return ComponentSet.from_dict(components)
    except DocumentError as exc:
        raise DocumentError(f"components.{exc.path}" if exc.path else "components", exc.message) from None


def document_from_dict(data):
    """Dispatch on ``type`` (or the keys of an untyped document)."""
    from lib.model import Assembly, Building, Program
    if not isinstance(data, dict):
        raise DocumentError("", f"expected a JSON object (a document), got {type(data).__name__}")
    kind = data.get("type")
    if kind is None:
        kind = ("building" if "levels" in data else "assembly" if "blocks" in data
                else "layout" if "outline_m" in data and "program" in data else "program")
    if not isinstance(kind, str):
        raise DocumentError("type", f"expected a document type name, got {type(kind).__name__}")
    if kind == "project":
        return _project_from_dict(data)
    readers = {"building": Building.from_dict, "assembly": Assembly.from_dict, "program": Program.from_dict,
               "layout": _layout_from_dict, "precast-layout": _layout_from_dict, "irregular": _irregular_from_dict,
               "components": _components_from_dict}
    if kind not in readers:
        raise DocumentError("type", f"expected one of building, layout, assembly, components, irregular, "
                                    f"program or project, got {kind!r}")
    return readers[kind](data)


def _components_from_dict(data):
    from lib.solvers.irregular.vector import ComponentSet
    return ComponentSet.from_dict(data)


def _project_from_dict(data):
    """A ``Project`` when the model has one, else its parts read by their own classes."""
    try:
        from lib.model.project import Project
    except ImportError:
        Project = None
    if Project is not None:
        return Project.from_dict(data)
    out = {"type": "project"}
    for key in ("building", "program", "layout", "assembly", "irregular"):
        part = data.get(key)
        if part is None:
            out[key] = None
            continue
        if isinstance(part, dict) and "type" not in part:
            part = {**part, "type": {"layout": "precast-layout"}.get(key, key)}
        try:
            out[key] = document_from_dict(part)
        except DocumentError as exc:
            raise DocumentError(f"{key}.{exc.path}" if exc.path else key, exc.message) from None
    return out


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m lib.exchange",
                description="Write a document as DXF (CAD), IFC4 (BIM) or a panel schedule CSV.")
    p.add_argument("format", choices=FORMATS, help="dxf: plan drawing; ifc: BIM model of a building; "
                                                   "csv: panel schedule of a precast layout")
    p.add_argument("input", help="a building, precast layout, assembly, components or project JSON file")
    p.add_argument("-o", "--output", help="file to write (default: INPUT with the format's extension)")
    p.add_argument("--no-structure", action="store_true", help="DXF of a building: leave out the structural grid")
    return p


def main(argv=None) -> int:
    try:
        args = build_parser().parse_args(argv)
        try:
            with open(args.input, "rb") as fh:
                raw = fh.read()
        except OSError as exc:
            raise InputError(f"cannot read {args.input}: {exc.strerror or exc}") from None
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(f"{args.input} is not a UTF-8 text file; expected a JSON document") from None
        try:
            doc = read_document(text)
        except DocumentError as exc:
            raise InputError(f"{args.input}: {exc}") from None
        if args.format not in formats_for(doc):
            raise InputError(f"{args.input}: {refusal(doc, args.format)}")
        options = {"structure": False} if args.no_structure else {}
        try:
            data = export(doc, args.format, **options)
        except ValueError as exc:   # a layout that cannot be cast, for instance
            raise InputError(f"{args.input}: {exc}") from None
        out = args.output or os.path.splitext(args.input)[0] + EXTENSIONS[args.format]
        try:
            with open(out, "wb") as fh:
                fh.write(data)
        except OSError as exc:
            raise InputError(f"cannot write {out}: {exc.strerror or exc}") from None
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out} ({len(data)} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

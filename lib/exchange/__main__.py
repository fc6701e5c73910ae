"""``python -m lib.exchange {dxf,ifc,csv} INPUT.json -o OUT``: write a document's exchange file.

INPUT is any Archistat document ``lib.model.load_document`` reads: a building, a precast
layout (as the Precast tool or its ``layout`` verb writes it), an assembly, a set of wall
components, an irregular document, or a project file of the app. Exit status 0 on success, 2 when the input cannot be read or cannot take the format
(one line on stderr says why and which formats it can take).
"""
from __future__ import annotations

import argparse
import os
import sys

from lib.model import DocumentError, load_document

from . import EXTENSIONS, FORMATS, export, formats_for, refusal


class InputError(Exception):
    """Input the command cannot use; its message is one plain line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        raise InputError(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m lib.exchange",
                description="Write a document as DXF (CAD), IFC4 (BIM) or a panel schedule CSV.")
    p.add_argument("format", choices=FORMATS, help="dxf: plan drawing; ifc: BIM model of a building; "
                                                   "csv: panel schedule of a precast layout")
    p.add_argument("input", help="a building, precast layout, assembly, components or project JSON file")
    p.add_argument("-o", "--output", help="file to write (default: INPUT with the format's extension)")
    p.add_argument("--no-structure", action="store_true", help="DXF of a building: leave out the structural grid")
    p.add_argument("--level", help="DXF of a building: write only the level with this id")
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
            doc = load_document(text)
        except DocumentError as exc:
            raise InputError(f"{args.input}: {exc}") from None
        if args.format not in formats_for(doc):
            raise InputError(f"{args.input}: {refusal(doc, args.format)}")
        options = {"structure": False} if args.no_structure else {}
        if args.level is not None:
            options["level"] = args.level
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

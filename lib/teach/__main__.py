"""Command line: ``python -m lib.teach check|list|gallery``.

    check EXERCISE.json SUBMISSION.json   the check's JSON on stdout (exit 0 whether it passes or not)
    list                                  the shipped exercises, one a line: id, tool, title, file
    gallery CLASS_DIR -o gallery.html     the class gallery, and grades.csv beside it

SUBMISSION.json is the tool's document, a project file or a submission document. Unreadable
or mismatched input exits with status 2 and one plain line on stderr.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from lib.model import DocumentError, Exercise, load_document


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _read(path: str) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise ValueError(f"cannot read {path}: {exc.strerror or exc}") from None


def _exercise(path: str) -> Exercise:
    try:
        doc = load_document(_read(path))
    except DocumentError as exc:
        raise ValueError(f"{path}: {exc}") from None
    if not isinstance(doc, Exercise):
        from lib.model import document_type
        kind = document_type(doc)
        raise ValueError(f"{path}: expected an exercise document, got {'an' if kind[0] in 'aeiou' else 'a'} {kind} document")
    return doc


def _submission(path: str):
    try:
        return load_document(_read(path))
    except DocumentError as exc:
        raise ValueError(f"{path}: {exc}") from None


def main(argv=None) -> int:
    parser = _Parser(prog="python -m lib.teach", description="Exercises, submissions and the class gallery.")
    sub = parser.add_subparsers(dest="verb", required=True, parser_class=_Parser)
    p_check = sub.add_parser("check", help="check a submission against an exercise; prints JSON")
    p_check.add_argument("exercise")
    p_check.add_argument("submission")
    sub.add_parser("list", help="the shipped exercises")
    p_gal = sub.add_parser("gallery", help="the class gallery as one HTML page, and grades.csv beside it")
    p_gal.add_argument("class_dir")
    p_gal.add_argument("-o", "--output", default="gallery.html")
    args = parser.parse_args(argv)
    from . import check, gallery_html, grades_csv, shipped_exercises
    try:
        if args.verb == "check":
            ex = _exercise(args.exercise)
            out = json.dumps(check(ex, _submission(args.submission)).to_json(), allow_nan=False)
        elif args.verb == "list":
            out = "\n".join(f"{i}\t{tool}\t{title}\t{path}" for i, title, tool, path in shipped_exercises())
        else:
            d = Path(args.class_dir)
            if not d.is_dir():
                raise ValueError(f"{args.class_dir} is not a folder")
            html_path = Path(args.output)
            html_path.parent.mkdir(parents=True, exist_ok=True)
            csv_path = html_path.with_name("grades.csv")
            from .gallery import load_class
            entries = load_class(d)
            html_path.write_text(gallery_html(d, entries=entries), encoding="utf-8")
            csv_path.write_text(grades_csv(d, entries=entries), encoding="utf-8")
            out = f"wrote {html_path} and {csv_path}"
    except (DocumentError, ValueError, OSError) as exc:   # MismatchError is a ValueError
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        sys.stdout.write(out + "\n")
        sys.stdout.flush()
    except BrokenPipeError:
        sys.stdout = None
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

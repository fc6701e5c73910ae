"""Command line of the Precast tool.

    python -m lib.solvers.precast layout program.json [--no-optimize] [--time-limit S] [--keep-outline]
    python -m lib.solvers.precast fill --length L --panels w1,w2,...
    python -m lib.solvers.precast move-wall layout.json --storey S --at X,Y --offset D [--keep-outline]
    python -m lib.solvers.precast swap layout.json ROOM_A ROOM_B [--keep-outline]

``--keep-outline`` keeps the outer walls where the program puts them during the casting;
the output's ``outline_cuts`` says how many cut panels that costs.
    python -m lib.solvers.precast building layout.json     (the layout as a Building document)

Each verb prints one JSON object on stdout. A bad document or input exits with status 2
and one plain line on stderr.
"""
from __future__ import annotations

import argparse
import json
import sys


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise ValueError(message)


def _read(path: str) -> str:
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read()
    except OSError as e:
        raise ValueError(f"cannot read {path}: {e.strerror}") from None


def _numbers(text: str, what: str, count=None) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"expected comma-separated numbers for {what}, got {text!r}") from None
    if count is not None and len(vals) != count:
        raise ValueError(f"expected {count} numbers for {what}, got {len(vals)}")
    return vals


def _layout(path: str):
    from lib.model import parse_json
    from lib.model.layout import Layout
    return Layout.from_dict(parse_json(_read(path)))


def main(argv=None) -> int:
    p = _Parser(prog="python -m lib.solvers.precast", description="Precast layouts and panel casting")
    sub = p.add_subparsers(dest="verb")
    a = sub.add_parser("layout")
    a.add_argument("program")
    a.add_argument("--no-optimize", action="store_true")
    a.add_argument("--time-limit", type=float, default=10.0)
    a.add_argument("--keep-outline", action="store_true")
    f = sub.add_parser("fill")
    f.add_argument("--length", required=True)
    f.add_argument("--panels", required=True)
    m = sub.add_parser("move-wall")
    m.add_argument("layout")
    m.add_argument("--storey", type=int, default=0)
    m.add_argument("--at", required=True)
    m.add_argument("--offset", type=float, required=True)
    m.add_argument("--keep-outline", action="store_true")
    s = sub.add_parser("swap")
    s.add_argument("layout")
    s.add_argument("room_a")
    s.add_argument("room_b")
    s.add_argument("--keep-outline", action="store_true")
    b = sub.add_parser("building")
    b.add_argument("layout")
    try:
        args = p.parse_args(argv)
        if args.verb is None:
            raise ValueError("expected a verb: layout, fill, move-wall, swap or building")
        out = _run(args)
    except (ValueError, KeyError, RecursionError) as e:   # DocumentError is a ValueError
        msg = str(e.args[0]) if isinstance(e, KeyError) and e.args else str(e)
        print(f"error: {msg}", file=sys.stderr)
        return 2
    json.dump(out, sys.stdout, allow_nan=False)
    sys.stdout.write("\n")
    return 0


def _run(args):
    from lib.model import Program
    from . import pipeline
    from .fill import fill_layer
    from .layout import layout_to_building
    if args.verb == "fill":
        length = _numbers(args.length, "--length", 1)[0]
        fill = fill_layer(length, _numbers(args.panels, "--panels"))
        return fill.to_dict()
    if args.verb == "layout":
        program = Program.from_json(_read(args.program))
        return pipeline.generate_layout(program, optimize=not args.no_optimize, time_limit_s=args.time_limit,
                                        keep_outline=args.keep_outline).to_dict()
    if args.verb == "move-wall":
        x, y = _numbers(args.at, "--at", 2)
        return pipeline.move_wall(_layout(args.layout), args.storey, x, y, args.offset,
                                  keep_outline=args.keep_outline).to_dict()
    if args.verb == "swap":
        return pipeline.swap_rooms(_layout(args.layout), args.room_a, args.room_b,
                                   keep_outline=args.keep_outline).to_dict()
    if args.verb == "building":
        from .casting import cast_layout
        layout = _layout(args.layout)
        ops = cast_layout(layout, optimize=False).openings_direct
        return layout_to_building(layout, openings=ops).to_dict()
    raise ValueError(f"unknown verb {args.verb!r}")


if __name__ == "__main__":
    sys.exit(main())

"""Command line: ``python -m lib.solvers.structural check|optimize|fe-check building.json``.

``fe-check [--mesh M]`` prints the FE model's load of every real column and wall beam beside
the tributary one, level by level (:func:`lib.solvers.structural.fe.fe_check`).

``explain --level L0 --element ID`` prints one grid element's load split into its parts (slab
areas, loads from above, beam reactions: they add up to its load), its capacity with the
equation it comes from, and its path to the ground (:mod:`lib.solvers.structural.explain`).

``check`` prints the consistency check's violations and every level's grid with loads,
capacities and feasibility as JSON; ``optimize [--global] [--time-limit S]`` prints the same
for the stabilized and optimized grids, with the added elements per level, and under the key
``"building"`` the input building with the added real columns and beams stored on its levels
(``Level.columns``, ``Level.beams``), ready to save: ``check`` of that document gives the
optimized grids again. A bad document or
argument exits with status 2 and one line on stderr.
"""
from __future__ import annotations

import argparse
import json
import sys

from lib.model import Building, DocumentError


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _load(path: str) -> Building:
    try:
        with open(path, "rb") as f:
            text = f.read()
    except OSError as e:
        raise ValueError(f"cannot read {path}: {e.strerror}") from None
    return Building.from_json(text)


def main(argv=None) -> int:
    parser = _Parser(prog="python -m lib.solvers.structural",
                     description="Rules, structural grids, loads and stabilization of masonry plans "
                                 "(Steiner et al. 2016); prints JSON.")
    sub = parser.add_subparsers(dest="verb", required=True, parser_class=_Parser)
    p_check = sub.add_parser("check", help="rules and structural check")
    p_check.add_argument("building")
    p_opt = sub.add_parser("optimize", help="stabilize and optimize the structural grids; the building with the "
                                            "added columns and beams is under \"building\"")
    p_opt.add_argument("building")
    p_opt.add_argument("--global", dest="global_mode", action="store_true", help="optimize all floors together")
    p_opt.add_argument("--time-limit", type=float, default=60.0, help="wall-clock limit in seconds (default 60)")
    p_fe = sub.add_parser("fe-check", help="plate-and-member FE loads beside the tributary loads, per level")
    p_fe.add_argument("building")
    p_fe.add_argument("--mesh", type=float, default=1.0, help="longest quad side in metres (default 1.0)")
    p_ex = sub.add_parser("explain", help="one element's load split into its parts, its capacity and its path "
                                          "to the ground")
    p_ex.add_argument("building")
    p_ex.add_argument("--level", required=True, help="level id (L0) or index")
    p_ex.add_argument("--element", required=True, help="grid id as check prints it (c3, b12, s0)")
    args = parser.parse_args(argv)
    from . import check_building, optimize_building
    try:
        building = _load(args.building)
        if args.verb == "check":
            out = check_building(building).to_dict()
        elif args.verb == "explain":
            from .explain import explain, to_json
            out = to_json(explain(building, args.level, args.element))
        elif args.verb == "fe-check":
            from .fe import fe_check
            out = fe_check(building, mesh_m=args.mesh).to_dict()
        else:
            out = optimize_building(building, global_mode=args.global_mode, time_limit_s=args.time_limit).to_dict()
    except (DocumentError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except Exception as e:           # a bug, not the input: still one line, status 1
        print(f"internal error ({type(e).__name__}: {e})", file=sys.stderr)
        return 1
    try:
        json.dump(out, sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
        sys.stdout.flush()
    except BrokenPipeError:         # the reader went away (``| head``): not an error of ours
        sys.stdout = None
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

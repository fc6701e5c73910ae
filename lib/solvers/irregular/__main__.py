"""Command line of the Irregular tool (Hua 2016).

    python -m lib.solvers.irregular raster program.json image.png [--seed S] [--iterations N] [--time-limit S]
    python -m lib.solvers.irregular segment image.png [--regions K]
    python -m lib.solvers.irregular match graphs.json
    python -m lib.solvers.irregular vector program.json components.json [--seed S]

Each prints one JSON object on stdout. A bad document or input exits with status 2 and one
plain line on stderr.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

from lib.model import ComponentSet, DocumentError, Program
from lib.model._read import parse_json

from . import ImageError, load_image, match_graphs, segment_image, synthesize_raster, synthesize_vector


class InputError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one plain line, status 2
        raise InputError(message)


def _read_text(path: str) -> bytes:
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None


def _program(path: str) -> Program:
    try:
        return Program.from_json(_read_text(path))
    except DocumentError as exc:
        raise InputError(f"{path}: {exc}") from None


def _coords(poly, digits: int = 3) -> list:
    if poly is None or poly.is_empty:
        return []
    return [[round(x, digits), round(y, digits)] for x, y in poly.exterior.coords[:-1]]


def _num(x: float, digits: int = 4) -> float:
    return round(float(x), digits) if math.isfinite(x) else None  # type: ignore[return-value]


def cmd_segment(args) -> dict:
    img = load_image(args.image)
    seg = segment_image(img, regions=args.regions, scale_m_per_px=args.scale, method=args.method)
    return {"regions": [{"index": r.index, "area_m2": _num(r.area_m2, 3), "pixels": r.pixels,
                         "polygon": _coords(r.polygon)} for r in seg.regions],
            "scale_m_per_px": seg.scale_m_per_px, "width_px": int(seg.labels.shape[1]),
            "height_px": int(seg.labels.shape[0]), "method": seg.method, "seconds": _num(seg.seconds),
            "doors": [_door_json(d) for d in seg.doors], "notes": list(seg.notes)}


def _door_json(d) -> dict:
    return {"start_m": [_num(v, 3) for v in d.start_m], "end_m": [_num(v, 3) for v in d.end_m],
            "width_m": _num(d.width_m, 3), "regions": list(d.regions)}


def _layout_json(lay) -> dict:
    return {"rooms": [{"name": r.name, "region": r.region, "part": list(r.part) if r.part else None,
                       "area_m2": _num(r.area_m2, 3), "desired_area_m2": r.desired_area_m2,
                       "area_error": _num(r.area_error), "cost": _num(r.cost), "shape_cost": _num(r.shape_cost),
                       "trimmed_m2": _num(r.trimmed_m2, 3), "polygon": _coords(r.polygon)} for r in lay.rooms],
            "topology_error": lay.topology_error, "geometric_cost": _num(lay.geometric_cost),
            "shape_cost": _num(lay.shape_cost), "mean_area_error": _num(lay.mean_area_error), "seed": lay.seed,
            "contacts": [{"rooms": [a, b], "shared_m": _num(c, 3)} for a, b, c in lay.contacts],
            "doors": [{"rooms": [a, b], "width_m": _num(w, 3)} for a, b, w in lay.doors]}


def cmd_raster(args) -> dict:
    program = _program(args.program)
    img = load_image(args.image)
    regions = args.regions or max(3, int(round(2.5 * len(program.rooms))))
    seg = segment_image(img, regions=regions, program=program, method=args.method)
    res = synthesize_raster(seg, program, seed=args.seed, iterations=args.iterations, results=args.results,
                            time_limit_s=args.time_limit)
    out = {"status": res.status}
    if res.best is not None:
        out.update(_layout_json(res.best))
    else:
        out.update({"rooms": [], "topology_error": None, "geometric_cost": None})
    out.update({"iterations": res.iterations, "seconds": _num(res.seconds + seg.seconds),
                "regions": len(seg.regions), "method": seg.method, "notes": list(seg.notes),
                "results": [_layout_json(lay) for lay in res.layouts[1:]]})
    return out


def cmd_match(args) -> dict:
    try:
        data = parse_json(_read_text(args.graphs))
    except DocumentError as exc:
        raise InputError(f"{args.graphs}: {exc}") from None
    if not isinstance(data, dict) or "P" not in data or "Q" not in data:
        raise InputError(f"{args.graphs}: expected an object with matrices \"P\" and \"Q\"")
    res = match_graphs(data["P"], data["Q"], seed=args.seed, time_limit_s=args.time_limit)
    return {"mapping": list(res.mapping) if res.mapping is not None else None, "valid": res.valid,
            "method": res.method, "seconds": _num(res.seconds, 5), "restarts": res.restarts,
            "proved_impossible": res.proved_impossible}


def cmd_vector(args) -> dict:
    program = _program(args.program)
    try:
        cs = ComponentSet.from_json(_read_text(args.components))
    except DocumentError as exc:
        raise InputError(f"{args.components}: {exc}") from None
    res = synthesize_vector(program, cs, seed=args.seed, time_limit_s=args.time_limit)
    return {"status": res.status,
            "rooms": [{"name": r.name, "region": r.region, "area_m2": _num(r.area_m2, 3),
                       "desired_area_m2": r.desired_area_m2, "m_over_A": _num(r.quality), "cost": _num(r.cost),
                       "polygon": _coords(r.polygon), "template": _coords(r.template)} for r in res.rooms],
            "mean_m_over_A": _num(res.mean_quality), "geometric_cost": _num(res.geometric_cost),
            "match_method": res.match_method, "rounds": res.rounds, "iterations": res.iterations,
            "seconds": _num(res.seconds), "components": res.components.to_dict()}


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 1, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m lib.solvers.irregular", description="Irregular layouts (Hua 2016)")
    sub = p.add_subparsers(dest="verb", required=True, parser_class=_Parser)
    r = sub.add_parser("raster", help="image + program -> annealed room assignment")
    r.add_argument("program")
    r.add_argument("image")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--iterations", type=_positive_int, default=4000)
    r.add_argument("--time-limit", type=_positive_float, default=20.0)
    r.add_argument("--regions", type=_positive_int, default=None)
    r.add_argument("--results", type=_positive_int, default=4)
    r.add_argument("--method", choices=("srm", "graph", "sketch"), default="srm",
                   help="a hand-drawn plan is read as one whatever the method")
    s = sub.add_parser("segment", help="image -> regions")
    s.add_argument("image")
    s.add_argument("--regions", type=_positive_int, default=20)
    s.add_argument("--scale", type=_positive_float, default=0.05, help="metres per pixel")
    s.add_argument("--method", choices=("srm", "graph", "sketch"), default="srm",
                   help="a hand-drawn plan is read as one whatever the method")
    m = sub.add_parser("match", help="graduated-assignment subgraph matching")
    m.add_argument("graphs")
    m.add_argument("--seed", type=int, default=0)
    m.add_argument("--time-limit", type=_positive_float, default=10.0)
    v = sub.add_parser("vector", help="program + wall components -> rooms")
    v.add_argument("program")
    v.add_argument("components")
    v.add_argument("--seed", type=int, default=0)
    v.add_argument("--time-limit", type=_positive_float, default=5.0)
    return p


def main(argv=None) -> int:
    try:
        args = build_parser().parse_args(argv)
        out = {"raster": cmd_raster, "segment": cmd_segment, "match": cmd_match, "vector": cmd_vector}[args.verb](args)
    except (InputError, DocumentError, ImageError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(out, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())

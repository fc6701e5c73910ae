"""Command line: ``python -m lib.solvers.masonry VERB ...`` (prints JSON on stdout).

    analyze a.json
    gradient a.json [--metric torque|tension]
    optimize a.json [--fix ID ...] [--thickness ID ...] [--orientation ID ...] [--volume ID ...]
                    [--rigid ID ...] [--gamma G] [--max-iter N] [--time-limit S]
                    [--method gradient|lbfgs] [--metric torque|tension]
    make NAME [--option value ...]      (NAME: t, arch, arch_on_columns, stack, harmonic_stack,
                                         shell, slabs, torus, barrel_vault, wall, cable_bridge)
    from-building BUILDING.json [--level ID | --all] [--slabs THICKNESS_M]
                                        (the plan's walls as blocks, printed as an assembly)
    tilt a.json [--azimuth DEG] [--tolerance DEG]
                                        (the largest tilt of gravity toward the azimuth, 0 = +x,
                                         90 = +y, at which it stands; bisection to 0.05° by default)

A bad document or input exits with status 2 and one line on stderr.
"""
from __future__ import annotations

import argparse
import inspect
import json
import sys

from lib.model import Assembly, DocumentError


def _fail(msg):
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(2)


def _load(path):
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        _fail(f"cannot read {path}: {exc.strerror}")
    try:
        return Assembly.from_json(text)
    except DocumentError as exc:
        _fail(f"{path}: {exc}")


def _make(name, options):
    from .generators import MODELS
    if name not in MODELS:
        _fail(f"unknown model {name!r}; expected one of {', '.join(sorted(MODELS))}")
    fn = MODELS[name]
    params = inspect.signature(fn).parameters
    kw = {}
    it = iter(options)
    for opt in it:
        if not opt.startswith("--"):
            _fail(f"expected --option value, got {opt!r}")
        key = opt[2:].replace("-", "_")
        if key not in params:
            _fail(f"model {name!r} has no option --{opt[2:]} (options: "
                  f"{', '.join('--' + p.replace('_', '-') for p in params)})")
        try:
            raw = next(it)
        except StopIteration:
            _fail(f"--{opt[2:]} needs a value")
        default = params[key].default
        if isinstance(default, (tuple, list)):
            _fail(f"--{opt[2:]} is a list of numbers and cannot be set from the command line")
        try:
            if isinstance(default, float):
                kw[key] = float(raw)
            elif isinstance(default, int) or default is None:
                kw[key] = int(raw)
            else:
                kw[key] = float(raw)
        except ValueError:
            _fail(f"--{opt[2:]}: expected {'a whole number' if not isinstance(default, float) else 'a number'}, "
                  f"got {raw!r}")
        if isinstance(kw[key], float) and kw[key] != kw[key]:
            _fail(f"--{opt[2:]}: expected a number, got {raw!r}")
    from .analysis import AssemblyError, prepare
    try:
        a = fn(**kw)
        prepare(a)    # a generated model must be one the tool can analyse
        return a
    except (ValueError, DocumentError, ZeroDivisionError, AssemblyError) as exc:
        _fail(f"make {name}: {exc or type(exc).__name__}")


def _from_building(rest):
    from lib.model import Building
    from .analysis import AssemblyError, prepare
    from .from_building import from_building
    p = argparse.ArgumentParser(prog="python -m lib.solvers.masonry from-building")
    p.error = _fail
    p.add_argument("path")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--level")
    g.add_argument("--all", action="store_true")
    p.add_argument("--slabs", type=float, default=None)
    args = p.parse_args(rest)
    try:
        with open(args.path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        _fail(f"cannot read {args.path}: {exc.strerror}")
    try:
        building = Building.from_json(text)
    except DocumentError as exc:
        _fail(f"{args.path}: {exc}")
    try:
        a = from_building(building, level=args.level, all_levels=args.all, slabs_m=args.slabs)
        prepare(a)     # blocks the tool can analyse
        return a
    except (ValueError, AssemblyError) as exc:
        _fail(str(exc))


def main(argv=None):
    from .analysis import AssemblyError, analyze
    from .gradient import gradient
    from .reshape import optimize
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    verb, rest = argv[0], argv[1:]
    try:
        if verb == "make":
            if not rest:
                _fail("make needs a model name")
            print(_make(rest[0], rest[1:]).to_json())
            return 0
        if verb == "from-building":
            print(_from_building(rest).to_json())
            return 0
        p = argparse.ArgumentParser(prog=f"python -m lib.solvers.masonry {verb}")
        p.error = _fail  # one plain line, status 2
        p.add_argument("path")
        if verb == "gradient":
            p.add_argument("--metric", choices=["torque", "tension"], default="torque")
        if verb == "optimize":
            for opt in ("fix", "thickness", "orientation", "volume", "rigid"):
                p.add_argument(f"--{opt}", nargs="+", default=[])
            p.add_argument("--gamma", type=float, default=0.0)
            p.add_argument("--max-iter", type=int, default=20)
            p.add_argument("--time-limit", type=float, default=60.0)
            p.add_argument("--method", choices=["gradient", "lbfgs"], default="gradient")
            p.add_argument("--metric", choices=["torque", "tension"], default="torque")
        if verb == "tilt":
            p.add_argument("--azimuth", type=float, default=0.0)
            p.add_argument("--tolerance", type=float, default=0.05)
        if verb not in ("analyze", "gradient", "optimize", "tilt"):
            _fail(f"unknown verb {verb!r}; expected analyze, gradient, optimize, tilt, from-building or make")
        args = p.parse_args(rest)
        a = _load(args.path)
        if verb == "analyze":
            out = analyze(a).to_dict()
        elif verb == "tilt":
            from .tilt import critical_tilt
            if not 0.001 <= args.tolerance <= 10.0:
                _fail(f"--tolerance: expected 0.001 to 10 degrees, got {args.tolerance:g}")
            out = critical_tilt(a, args.azimuth, args.tolerance)
        elif verb == "gradient":
            r = gradient(a, metric=args.metric)
            out = {"gradient": r.to_dict()["gradient"], "infeasibility": r.infeasibility, "seconds": r.seconds,
                   "cables": r.to_dict()["cables"]}
        else:
            r = optimize(a, fix=args.fix, thickness=args.thickness, orientation=args.orientation, volume=args.volume,
                         rigid=args.rigid, gamma=args.gamma, max_iter=args.max_iter, time_limit_s=args.time_limit,
                         method=args.method, metric=args.metric)
            out = r.to_dict()
        print(json.dumps(_nulls(out), allow_nan=False, default=float))
        return 0
    except AssemblyError as exc:
        _fail(str(exc))


def _nulls(obj):
    """NaN (no QP solution) becomes null: JSON has no NaN."""
    if isinstance(obj, float) and obj != obj:
        return None
    if isinstance(obj, dict):
        return {k: _nulls(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_nulls(v) for v in obj]
    return obj


if __name__ == "__main__":
    sys.exit(main())

"""Command line of the sweeps: one JSON table per run.

    python -m lib.explore arch-threshold --voussoirs 12 20 40 [--scheduler ADDRESS] [--workers N]
    python -m lib.explore precast-weights PROGRAM.json --lambdas 0 0.5 1 2 [--weight precast]
    python -m lib.explore structure-materials BUILDING.json --c-wall 2000 5000 10000

Each prints ``{"results": [...], "workers": k, "seconds": s, "status": ..., "failed": n}``:
one row per design in the order given; a design that failed keeps its row with ``"error"``.
Exit status 0 when every design was computed, 1 when some failed (the table is still
printed), 2 for a bad argument or document (one plain line on stderr).
"""
from __future__ import annotations

import argparse
import json
import math
import sys


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise ValueError(message)


def _read(path):
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read()
    except OSError as e:
        raise ValueError(f"cannot read {path}: {e.strerror}") from None


def _cluster_flags(p):
    p.add_argument("--scheduler", help="address of a running Dask scheduler (default: a local cluster)")
    p.add_argument("--workers", type=int, help="worker processes of the local cluster (default: the cores)")
    p.add_argument("--sweep-time-limit", type=float, default=None,
                   help="wall-clock budget of the whole sweep in seconds (default: none)")


def _parser():
    p = _Parser(prog="python -m lib.explore", description="Design sweeps on Dask; prints a JSON table.")
    sub = p.add_subparsers(dest="verb")
    a = sub.add_parser("arch-threshold", help="least t/R of a semicircular arch of N voussoirs")
    a.add_argument("--voussoirs", type=int, nargs="+", required=True)
    a.add_argument("--tolerance", type=float, default=1e-5)
    _cluster_flags(a)
    w = sub.add_parser("precast-weights", help="cut panels and area error over λ values")
    w.add_argument("program")
    w.add_argument("--lambdas", type=float, nargs="+", required=True)
    w.add_argument("--weight", default="precast", choices=("area", "aspect", "boundary", "precast"))
    w.add_argument("--time-limit", type=float, default=5.0, help="budget of each layout in seconds")
    _cluster_flags(w)
    s = sub.add_parser("structure-materials", help="feasibility and added members over C_wall values")
    s.add_argument("building")
    s.add_argument("--c-wall", type=float, nargs="+", required=True, help="wall strengths C_wall in kN/m²")
    s.add_argument("--time-limit", type=float, default=20.0, help="budget of each stabilization in seconds")
    _cluster_flags(s)
    return p


def _plan(args):
    """(task function, parameter dicts, common kwargs, output keys) for the verb; validates first."""
    from . import tasks
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"expected --workers of at least 1, got {args.workers}")
    if args.verb == "arch-threshold":
        bad = [n for n in args.voussoirs if n < 2]
        if bad:
            raise ValueError(f"expected voussoir counts of at least 2, got {bad[0]}")
        return (tasks.arch_threshold, [{"voussoirs": n, "tolerance": args.tolerance} for n in args.voussoirs],
                None, ("voussoirs", "t_over_R"))
    if args.time_limit <= 0 or not math.isfinite(args.time_limit):
        raise ValueError(f"expected a positive --time-limit in seconds, got {args.time_limit}")
    if args.verb == "precast-weights":
        from lib.model import Program
        text = _read(args.program)
        Program.from_json(text)      # a bad document fails here, once, not on every worker
        bad = [v for v in args.lambdas if not (math.isfinite(v) and v >= 0)]
        if bad:
            raise ValueError(f"expected λ values ≥ 0, got {bad[0]}")
        return (tasks.precast_weight, [{"lam": v} for v in args.lambdas],
                {"program_json": text, "weight": args.weight, "time_limit_s": args.time_limit},
                ("lam", "cuts", "cuts_direct", "area_error", "missing_adjacencies", "layout_status"))
    if args.verb == "structure-materials":
        from lib.model import Building
        text = _read(args.building)
        Building.from_json(text)
        bad = [v for v in args.c_wall if not (math.isfinite(v) and v > 0)]
        if bad:
            raise ValueError(f"expected positive C_wall values in kN/m², got {bad[0]}")
        return (tasks.structure_material, [{"C_wall_kN_m2": v} for v in args.c_wall],
                {"building_json": text, "time_limit_s": args.time_limit},
                ("C_wall_kN_m2", "feasible", "stabilized", "real_columns", "real_beams", "wall_columns",
                 "optimize_status"))
    raise ValueError("expected a verb: arch-threshold, precast-weights or structure-materials")


def _row(r, keys):
    out = {k: r.get(k) for k in keys}
    if r.get("status") == "failed":
        out["error"] = r.get("error")
    return out


def main(argv=None) -> int:
    try:
        args = _parser().parse_args(argv)
        if args.verb is None:
            raise ValueError("expected a verb: arch-threshold, precast-weights or structure-materials")
        fn, params, common, keys = _plan(args)
        from .sweep import sweep
        res = sweep(fn, params, scheduler=args.scheduler, workers=args.workers, common=common,
                    time_limit_s=args.sweep_time_limit)
    except (ValueError, OSError) as e:    # DocumentError is a ValueError; OSError: no scheduler there
        print(f"error: {e}", file=sys.stderr)
        return 2
    except Exception as e:                # a bug or a cluster that would not start: still one line
        print(f"internal error ({type(e).__name__}: {e})", file=sys.stderr)
        return 1
    out = {"results": [_row(r, keys) for r in res.rows], "workers": res.workers, "seconds": round(res.seconds, 3),
           "status": res.status, "failed": len(res.failures)}
    try:
        json.dump(out, sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
        sys.stdout.flush()
    except BrokenPipeError:
        sys.stdout = None
    return 1 if res.failures or res.status != "done" else 0


if __name__ == "__main__":
    raise SystemExit(main())

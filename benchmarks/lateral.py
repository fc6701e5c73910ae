"""A Structure plan as masonry (issue 17 §1–2): what Send to Masonry makes and how long the
tilting table takes, beside the issue's target (< 10 s per direction for the two-storey house).

Run from the repository root: ``python benchmarks/lateral.py``. Prints

1. from-building for each example building, the ground floor alone and the whole building
   (storeys on 0.2 m slabs, as the Structure tab sends it): blocks, openings, m³ and the
   seconds to make them (median of 5; wall-clock and CPU);
2. the tilting table of the two-storey house toward +x, +y, −x and −y (the Structure tab's
   "Lean it four ways", bisection to 0.05°): the angle, its acceleration, the mode, what falls
   first in the tab's words, and the seconds per direction against the 10 s target.

Whiting 2012 gives no timing for a building (it analyses no plan); Steiner 2016 checks gravity
only (§7 names lateral loads as the gap), so the targets are the issue's.
``python benchmarks/lateral.py make`` prints the first table alone.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lib.model import Building  # noqa: E402
from lib.views import plan_lateral as L  # noqa: E402

EXAMPLES = sorted((ROOT / "examples" / "buildings").glob("[0-9][0-9]_*.json"))
TARGET_S = 10.0


def _timed(fn, repeat=5):
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return out, sorted(walls)[repeat // 2], sorted(cpus)[repeat // 2]


def make_table() -> None:
    print("from-building (Send to Masonry), median of 5")
    print(f"{'building':<24} {'what':<34} {'blocks':>6} {'openings':>8} {'m³':>7} {'wall s':>7} {'CPU s':>6}")
    for path in EXAMPLES:
        b = Building.from_json(path.read_text())
        for choice in (b.levels[0].id, L.WHOLE):
            made, wall, cpu = _timed(lambda: L.make_assembly(b, choice))
            print(f"{path.stem:<24} {made.what:<34} {made.n_blocks:>6} {made.n_openings:>8} "
                  f"{made.volume_m3:>7.1f} {wall:>7.3f} {cpu:>6.3f}")


def tilt_table() -> None:
    b = Building.from_json((ROOT / "examples" / "buildings" / "02_house_two_storey.json").read_text())
    made = L.make_assembly(b, L.WHOLE)
    print(f"\ntilting table of the two-storey house, {made.sentence()}; target < {TARGET_S:g} s per direction")
    print(f"{'toward':<11} {'lean °':>7} {'g':>5} {'mode':<9} {'s':>6} {'CPU s':>6} {'target':<7} what falls first")
    from lib.solvers.masonry.tilt import critical_tilt
    for label, azimuth in L.DIRECTIONS:
        w, c = time.perf_counter(), time.process_time()
        r = critical_tilt(made.assembly, azimuth, 0.05)
        wall, cpu = time.perf_counter() - w, time.process_time() - c
        sentence = L.lean_sentence(b, made.assembly, label, r)
        what = sentence.split(" before ", 1)[-1]
        print(f"{label + ' (' + L.COMPASS[label] + ')':<11} {r['critical_tilt_deg']:>7.2f} "
              f"{r['critical_acceleration_g']:>5.2f} {r['mode']:<9} {wall:>6.1f} {cpu:>6.1f} "
              f"{'met' if wall < TARGET_S else 'missed':<7} {what}")


if __name__ == "__main__":
    make_table()
    if sys.argv[1:] != ["make"]:
        tilt_table()

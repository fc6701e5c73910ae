"""Speed and quality of the Structure tool beside Steiner et al. 2016 (§6.2, Table 1).

Run from the repository root: ``python benchmarks/structure.py``. Prints

1. ``check`` (consistency check + grids + loads of every level) per example, median of
   repeated runs, beside the paper's "several milliseconds" (C#), target < 50 ms for D;
2. per-floor and global optimization per example (target < 5 s for B; the paper: 45 s to
   minutes with fmincon);
   Wall-clock and CPU seconds are both printed: on a shared machine they differ.
3. RC / WC / RB per floor beside the "Tool" column of Table 1. The look-alikes are not the
   paper's plans, so the counts are expected to differ: both are printed.
4. Stabilization outcomes on weak materials (3 × 3 and 4 × 4 rooms of 5 m, three storeys,
   C_wall 300 kN/m², C_col 3000 kN; and 1 kN/m² / 1 kN "impossible" materials): time, status,
   real columns added, the C_wall that would do and whether it was checked. Before, these ran
   into the 60 s limit with 182 (3 × 3) and 336–364 (4 × 4) real columns and stayed unstable.
5. The FE check (``fe_check``, PyNite plates, 1 m mesh) on A–D beside the paper's SAP2000 runs
   (30 s for B, 5 minutes for D, §6.2), with the FE / tributary ratios and the supports that
   lifted off (walls and columns push but cannot pull).
6. Stabilization beside hand designs (issue 18): single storeys on weak walls where a hand
   design of a regular bay grid passes ``check`` (7.5 × 6 m at C_wall 60 and 80 kN/m², four
   columns; 12 × 9 m at 80, six columns), a four-room 12.1 × 9.35 m plan, and the weak-walls
   example: real columns added against the hand design, seconds, and the C_wall hint.
   ``python benchmarks/structure.py hand`` prints this table alone.
7. The least C_wall that works, by bisection, on the weak-walls example and the four-room plan at
   C_wall 60: each value tried is checked with the ground floor stopped at its first stable grid
   (now) against merged and laid out as in a full optimization (before), same run, with the
   values found (710 and 79 kN/m²: 700 and 78 fail). ``python benchmarks/structure.py hint``
   prints this table alone.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "structural"))   # the test plans (structural_helpers)

from lib.model import Building, Level, Materials  # noqa: E402
from lib.solvers.structural import added_elements, check_building, optimize_building  # noqa: E402
from timing import median_time  # noqa: E402
from structural_helpers import rooms_building  # noqa: E402

EXAMPLES = sorted((ROOT / "examples" / "buildings").glob("1[1-4]_building_*.json"))
# Table 1, "Tool" columns: (RC, WC, RB) per floor, top floor first for building D
PAPER = {"A": [(2, 2, 3)], "B": [(18, 14, 29)], "C": [(7, 7, 18)],
         "D": [(1, 2, 2), (0, 0, 0), (1, 2, 2), (4, 4, 7)]}


def main() -> None:
    buildings = [(p.stem.split("_")[-1], Building.from_json(p.read_text())) for p in EXAMPLES]
    # E (not in the paper): two open 16 x 16 m floors with C_col = 2000 kN, where lighter
    # columns upstairs spare the ground floor, the trade-off user 2 found for building D
    buildings.append(("E", Building(levels=tuple(Level(f"E{i}", 3.0, (0.0, 0.0, 16.0, 16.0)) for i in range(2)),
                                    materials=Materials(C_col_kN=2000.0), name="two open floors")))
    print("check (rules + grids + loads + feasibility), median of 20 runs")
    print(f"{'building':<11}{'levels':>5}{'columns':>9}{'beams':>7}{'ms':>9}   paper")
    for name, b in buildings:
        r = check_building(b)
        ms = 1000 * median_time(lambda: check_building(b), 20)[0]
        cols = sum(len(lv.grid.columns) for lv in r.levels)
        beams = sum(len(lv.grid.beams) for lv in r.levels)
        print(f"{name:<9}{len(b.levels):>7}{cols:>9}{beams:>7}{ms:>9.1f}   several ms (C#)")
    print()
    print("optimization (stabilize, merge, lay out), one run each")
    print(f"{'building':<9}{'mode':<10}{'s':>8}{'cpu s':>8}{'RC':>5}{'WC':>5}{'RB':>5}   status   paper")
    results = {}
    for name, b in buildings:
        for mode in ("per-floor", "global"):
            t, c = time.perf_counter(), time.process_time()
            res = optimize_building(b, global_mode=(mode == "global"), time_limit_s=60)
            s, cpu = time.perf_counter() - t, time.process_time() - c
            results[(name, mode)] = res
            tot = res.totals
            print(f"{name:<9}{mode:<10}{s:>8.2f}{cpu:>8.2f}{tot['real_columns']:>5}{tot['wall_columns']:>5}"
                  f"{tot['real_beams']:>5}   {res.status:<8} 45 s to minutes (fmincon)")
    print()
    print("added elements per floor beside Table 1 (Tool); floors top first")
    print(f"{'building':<9}{'floor':>6}   {'ours RC/WC/RB':<15}{'global RC/WC/RB':<17}{'paper RC/WC/RB':<15}")
    for name, b in buildings:
        per = sorted(results[(name, "per-floor")].levels, key=lambda lv: -lv.index)
        glob = sorted(results[(name, "global")].levels, key=lambda lv: -lv.index)
        for k, (p, g) in enumerate(zip(per, glob)):
            paper = PAPER.get(name, [])[k] if k < len(PAPER.get(name, [])) else None
            fmt = lambda a: f"{a['real_columns']}/{a['wall_columns']}/{a['real_beams']}"
            print(f"{name:<9}{p.index:>6}   {fmt(p.added):<15}{fmt(g.added):<17}"
                  f"{'/'.join(map(str, paper)) if paper else '-':<15}")
    print()
    print("accepted layout stored in the plan (per-floor result), saved as JSON and checked again")
    print(f"{'building':<9}{'stored columns':>15}{'stored beams':>13}{'check':>9}   {'RC/WC/RB again':<15}")
    for name, b in buildings:
        res = results[(name, "per-floor")]
        saved = Building.from_json(res.optimized.to_json())
        again = check_building(saved)
        tot = {"real_columns": 0, "wall_columns": 0, "real_beams": 0}
        for lv, cl in zip(res.levels, again.levels):
            for key, v in added_elements(lv.stages[0][1], cl.grid).items():
                tot[key] += v
        print(f"{name:<9}{sum(len(lv.columns) for lv in saved.levels):>15}{sum(len(lv.beams) for lv in saved.levels):>13}"
              f"{'stable' if again.feasible else 'UNSTABLE':>9}   "
              f"{tot['real_columns']}/{tot['wall_columns']}/{tot['real_beams']}")
    print()
    weak_walls()
    print()
    fe_times(buildings, results)
    print()
    hand_designs()
    print()
    hint_bisection()


def _storey(w, h, C_wall, columns=(), beams=(), rooms=()) -> Building:
    return Building(levels=(Level("L0", 3.0, (0.0, 0.0, w, h), columns=tuple(columns), beams=tuple(beams),
                                  rooms=tuple(rooms)),),
                    materials=Materials(C_wall_kN_m2=C_wall, C_ceil_kN_m2=25.0, wall_thickness_m=0.25))


def _hand(w, h, C_wall, xs, ys) -> Building:
    from lib.model import Beam, Column
    cols = [Column(f"C{i}", x, y) for i, (x, y) in enumerate((x, y) for x in xs for y in ys)]
    beams = [Beam(f"BX{i}", x, 0.0, x, h) for i, x in enumerate(xs)] + [Beam(f"BY{i}", 0.0, y, w, y)
                                                                        for i, y in enumerate(ys)]
    return _storey(w, h, C_wall, cols, beams)


def hand_designs() -> None:
    from lib.model import Room
    x, y = 6.05, 4.675
    four = [Room("R1", (0, 0, x, y)), Room("R2", (x, 0, 12.1, y)), Room("R3", (0, y, x, 9.35)),
            Room("R4", (x, y, 12.1, 9.35))]
    weak = Building.from_json((ROOT / "examples" / "buildings" / "15_weak_walls.json").read_text())
    cases = [("7.5x6 C_wall 60", _storey(7.5, 6, 60.0), _hand(7.5, 6, 60.0, (2.5, 5.0), (2.0, 4.0)),
              "unstable, hint C_wall 90"),
             ("7.5x6 C_wall 80", _storey(7.5, 6, 80.0), _hand(7.5, 6, 80.0, (2.5, 5.0), (2.0, 4.0)),
              "unstable, hint C_wall 90"),
             ("12x9 C_wall 80", _storey(12, 9, 80.0), _hand(12, 9, 80.0, (3.0, 6.0, 9.0), (3.0, 6.0)), "7/12/9"),
             ("4 rooms C_wall 100", _storey(12.1, 9.35, 100.0, rooms=four), None, "unstable, hint 150"),
             ("4 rooms C_wall 60", _storey(12.1, 9.35, 60.0, rooms=four), None, "unstable, hint 150"),
             ("15_weak_walls", weak, None, "unstable, hint 830 (800 already works)")]
    print("stabilization beside hand designs (one storey unless named), one run each, 120 s limit")
    print(f"{'case':<20}{'hand RC':>8}{'hand check':>11}{'RC/WC/RB':>10}{'RC - hand':>10}{'s':>7}{'cpu s':>7}"
          f"   {'status':<9}{'saved+check':<12}{'C_wall hint':<16}before")
    for name, b, hand, before in cases:
        hand_rc = "-" if hand is None else str(len(hand.levels[0].columns))
        hand_ok = "-" if hand is None else ("passes" if check_building(hand).feasible else "FAILS")
        t, c = time.perf_counter(), time.process_time()
        res = optimize_building(b, time_limit_s=120)
        sec, cpu = time.perf_counter() - t, time.process_time() - c
        tot = res.totals
        diff = "-" if hand is None or res.status != "stable" else f"{tot['real_columns'] - len(hand.levels[0].columns):+d}"
        saved = "-"
        if res.status == "stable":
            saved = "stable" if check_building(Building.from_json(res.optimized.to_json())).feasible else "UNSTABLE"
        hint = "-"
        if res.needed and "C_wall_kN_m2" in res.needed:
            hint = f"{res.needed['C_wall_kN_m2']:g}{' checked' if res.needed_checked else ''}"
        counts = f"{tot['real_columns']}/{tot['wall_columns']}/{tot['real_beams']}"
        print(f"{name:<20}{hand_rc:>8}{hand_ok:>11}{counts:>10}{diff:>10}{sec:>7.2f}{cpu:>7.2f}   "
              f"{res.status:<9}{saved:<12}{hint:<16}{before}")


def hint_bisection() -> None:
    from lib.model import Room
    from lib.solvers.structural import optimize
    x, y = 6.05, 4.675
    four = [Room("R1", (0, 0, x, y)), Room("R2", (x, 0, 12.1, y)), Room("R3", (0, y, x, 9.35)),
            Room("R4", (x, y, 12.1, 9.35))]
    weak = Building.from_json((ROOT / "examples" / "buildings" / "15_weak_walls.json").read_text())
    cases = [("15_weak_walls", weak), ("4 rooms C_wall 60", _storey(12.1, 9.35, 60.0, rooms=four))]
    chain = optimize._per_floor

    def merged_checks(*args, stable_only=False, **kw):       # the check as it was: every level merged
        return chain(*args, **kw)
    print("least C_wall that works (bisection over two-figure values), one run each, 300 s limit")
    print(f"{'case':<20}{'checks':<26}{'s':>7}{'cpu s':>7}   {'hint':<8}{'fails below':<14}status")
    for name, b in cases:
        for label, fn in (("merged (before)", merged_checks), ("first stable (now)", chain)):
            optimize._per_floor = fn
            try:
                t, c = time.perf_counter(), time.process_time()
                res = optimize_building(b, time_limit_s=300)
                sec, cpu = time.perf_counter() - t, time.process_time() - c
            finally:
                optimize._per_floor = chain
            hint = f"{res.needed['C_wall_kN_m2']:g}" if res.needed and "C_wall_kN_m2" in res.needed else "-"
            below = res.reason.split("; with C_wall ", 1)[1].split(" kN/m²")[0] if "; with C_wall " in res.reason else "-"
            least = "" if "less may do" not in res.reason else " (time limit: less may do)"
            print(f"{name:<20}{label:<26}{sec:>7.2f}{cpu:>7.2f}   {hint:<8}{below:<14}{res.status}{least}")


def weak_walls() -> None:
    cases = [("3x3 weak", rooms_building(3, C_wall_kN_m2=300.0, C_col_kN=3000.0), "182 RC, 60 s, unstable"),
             ("4x4 weak", rooms_building(4, C_wall_kN_m2=300.0, C_col_kN=3000.0), "336-364 RC, 60 s, unstable"),
             ("3x3 1/1/1", rooms_building(3, C_wall_kN_m2=1.0, C_col_kN=1.0, C_concentrate_kN_m2=1.0),
              "317 RC added (app)"),
             ("E 100 kN", Building(levels=tuple(Level(f"E{i}", 3.0, (0.0, 0.0, 16.0, 16.0)) for i in range(2)),
                                   materials=Materials(C_col_kN=100.0)), "-")]
    print("stabilization on weak materials (3 storeys of n x n rooms of 5 m), one run each, 60 s limit")
    print(f"{'case':<11}{'mode':<10}{'s':>7}{'status':>10}{'RC':>5}{'RC drawn':>9}   {'needed':<28}{'checked':<8}  before")
    for name, b, before in cases:
        for mode in ("per-floor", "global"):
            t = time.perf_counter()
            res = optimize_building(b, global_mode=(mode == "global"), time_limit_s=60)
            sec = time.perf_counter() - t
            drawn = sum(lv.members["real_columns"] for lv in res.levels)
            need = ", ".join(f"{k} {v:g}" if not isinstance(v, dict) else
                             f"{k} " + "/".join(f"L{lv}:{x:g}" for lv, x in sorted(v.items()))
                             for k, v in (res.needed or {}).items())
            print(f"{name:<11}{mode:<10}{sec:>7.2f}{res.status:>10}{res.totals['real_columns']:>5}{drawn:>9}   "
                  f"{need or '-':<28}{str(res.needed_checked):<8}  {before}")


def fe_times(buildings, results) -> None:
    from lib.solvers.structural.fe import fe_check
    paper = {"B": "30 s (SAP2000)", "D": "5 min (SAP2000)"}
    print("FE check (PyNite MITC4 plates + members, 1 m mesh), one run each after a warm-up")
    print(f"{'building':<11}{'levels':>5}{'s':>8}{'max |reaction - load| kN':>26}{'col ratio':>16}"
          f"{'wall ratio':>16}{'lifted':>8}{'partly':>8}   paper")
    fe_check(buildings[0][1])                                  # imports PyNite (about 3 s once)
    rows = [(name, b) for name, b in buildings if name in "ABCD"]
    rows += [(f"{name} opt.", results[(name, "per-floor")].optimized) for name, _ in rows]
    for name, b in rows:
        r = fe_check(b)
        err = max(abs(lv.fe_reaction_kN - lv.load_kN) for lv in r.levels)
        cols = [e.ratio for lv in r.levels for e in lv.columns if e.ratio is not None]
        walls = [e.ratio for lv in r.levels for e in lv.beams if e.ratio is not None]
        rng = (lambda v: f"{min(v):.2f}..{max(v):.2f}" if v else "-")
        lifted = sum(len(lv.lifted_off) for lv in r.levels)
        partly = sum(len(lv.partly_lifted) for lv in r.levels)
        print(f"{name:<11}{len(r.levels):>5}{r.seconds:>8.2f}{err:>26.2e}{rng(cols):>16}{rng(walls):>16}"
              f"{lifted:>8}{partly:>8}   {paper.get(name, '-')}")
    print("(opt.: the accepted per-floor layout, with its added columns. Supports push but cannot pull: one")
    print(" that would pull lifts off and carries 0 (lifted: whole columns and walls; partly: walls with")
    print(" a lifted part, mostly slab corners). Elastically, D's column c20 pulled -573 kN, C's wall b29 -254 kN)")


if __name__ == "__main__":
    if sys.argv[1:] == ["hand"]:
        hand_designs()
    elif sys.argv[1:] == ["hint"]:
        hint_bisection()
    else:
        main()

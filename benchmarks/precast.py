"""Precast benchmark: optimization time, cut counts, DP against the integer program.

    python benchmarks/precast.py

Figures from Liu et al. 2013 (§7, Figs. 5 and 8): proxy optimization of a 14-room layout
about 2 s and of the two-storey house 3.5 s (C# on a 2.66 GHz Xeon X5550); cuts direct →
optimized 49 → 9, 56 → 20 and 72 → 26.
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

# The problems here are small and dense; on a shared two-core machine OpenBLAS's worker threads
# then spin against other processes and one 43 × 56 SVD can take 50 ms instead of 0.3 ms.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lib.model import Program  # noqa: E402
from lib.solvers.precast import (fill_layer_milp, fill_layers_shared_milp, generate_layout,  # noqa: E402
                                 initial_layout, optimize_proxies, run_pipeline)
from lib.solvers.precast.fill import Filler  # noqa: E402
from lib.solvers.precast.layout import area_error_mean_and_worst  # noqa: E402
from timing import median_time  # noqa: E402

PROGRAMS = sorted((ROOT / "examples" / "programs").glob("*.json"))


def main():
    progs = {p.stem: Program.from_json(p.read_text()) for p in PROGRAMS}
    print("Proxy optimization time (median and best of 5; SLSQP on the null space of the equalities;")
    print("the machine is shared, so the best run is the cleaner figure)")
    print(f"{'example':34s} {'rooms':>5s} {'vars':>5s} {'median s':>8s} {'best s':>7s} {'paper s':>8s} "
          f"{'target s':>8s} {'C before':>9s} {'C after':>9s}")
    paper = {"01_apartment_14_rooms": (2.0, 0.3), "03_two_storey_house": (3.5, 0.6)}
    for name, p in progs.items():
        lay = initial_layout(p)
        t, tmin, res = median_time(lambda: optimize_proxies(lay))
        ref, target = paper.get(name, (None, None))
        print(f"{name:34s} {len(p.rooms):5d} {4 * len(p.rooms):5d} {t:8.3f} {tmin:7.3f} {ref or '-':>8} "
              f"{target or '-':>8} "
              f"{res.cost_before:9.2f} {res.cost_after:9.2f}")
    print()
    print("Whole pipeline and casting (partition and search → optimization → regeneration → casting);")
    print("missing: connections of the program the final layout misses, with §4's partition and swap pass")
    print("alone → with the slicing-tree search")
    print(f"{'example':34s} {'pipeline s':>10s} {'search s':>8s} {'cast s':>7s} {'cuts direct':>11s} "
          f"{'cuts opt':>8s} {'saved':>6s} {'max shift m':>11s} {'missing':>9s}")
    results = {}
    for name, p in progs.items():
        t, _, res = median_time(lambda: generate_layout(p), repeat=3)
        ts, _, _ = median_time(lambda: initial_layout(p), repeat=3)
        before = run_pipeline(initial_layout(p, trials=48, search=False))   # the tool before the search
        results[name] = res
        c = res.casting
        saved = 1 - c.cuts_optimized / max(1, c.cuts_direct)
        miss = f"{len(before.missing_adjacencies)} → {len(res.missing_adjacencies)}"
        print(f"{name:34s} {t:10.3f} {ts:8.3f} {c.seconds:7.3f} {c.cuts_direct:11d} {c.cuts_optimized:8d} "
              f"{saved:6.0%} {c.max_shift_m:11.3f} {miss:>9s}")
    print(f"{'paper, Fig. 5 (single storey)':34s} {'':10s} {'':7s} {49:11d} {9:8d} {1 - 9 / 49:6.0%}")
    print(f"{'paper, Fig. 8 plan 1':34s} {'':10s} {'':7s} {56:11d} {20:8d} {1 - 20 / 56:6.0%}")
    print(f"{'paper, Fig. 8 plan 2':34s} {'':10s} {'':7s} {72:11d} {26:8d} {1 - 26 / 72:6.0%}   (target ≥ 65 %)")
    print()
    print("Areas against the targets scaled to the outline (a program's areas are proportions of it),")
    print("and keeping the outline: the cut panels it costs (the traverse otherwise moves outer walls ≤ 0.3 m)")
    print(f"{'example':34s} {'Σtarget/outline':>15s} {'mean err':>8s} {'max err':>7s} {'worst room':>16s} "
          f"{'cuts':>5s} {'kept: cuts':>10s} {'+cuts':>5s} {'outline moved → kept':>24s}")
    for name, p in progs.items():
        free = generate_layout(p, time_limit_s=20.0)
        kept = generate_layout(p, time_limit_s=20.0, keep_outline=True)
        mean, worst = area_error_mean_and_worst(free.area_errors)
        W, H = p.outline_m
        ratio = sum(r.area_m2 for r in p.rooms) / (p.storeys * W * H)
        moved = f"{free.layout.outline_m[0]:g}×{free.layout.outline_m[1]:g} → {kept.layout.outline_m[0]:g}×{kept.layout.outline_m[1]:g}"
        print(f"{name:34s} {ratio:15.3f} {mean:8.1%} {abs(worst.error):7.1%} {worst.name:>16s} "
              f"{free.casting.cuts_optimized:5d} {kept.casting.cuts_optimized:10d} {kept.casting.outline_cuts:5d} {moved:>24s}")
    print(f"{'goal (mean ≤ 10 %, no room over 25 %)':34s} {'':15s} {0.10:8.0%} {0.25:7.0%}")
    print()
    print("Sent to Structure (Steiner et al. 2016, §3.2): the building a layout becomes, checked by the Structure")
    print("tool's rules without their adjustments; longest room (rules: under 8 m) and the stair room against the")
    print("straight stair it must hold (run ≥ 4.8 m + its width for a 3 m storey)")
    from lib.solvers.precast.handover import structure_issues
    from lib.solvers.structural.rules import consistency_check
    print(f"{'example':34s} {'longest room m':>14s} {'stair room m':>13s} {'stair m':>11s} {'violations':>10s} "
          f"{'rooms told':>24s}")
    for name, res in results.items():
        b = res.building()
        longest = max(max(r.rect[2] - r.rect[0], r.rect[3] - r.rect[1]) for lv in b.levels for r in lv.rooms)
        stair_room = next((r.rect for r in res.layout.rooms if r.kind == "stair"), None)
        stair = next((st for lv in b.levels for st in lv.stairs), None)
        room_txt = f"{stair_room[2] - stair_room[0]:.2f}×{stair_room[3] - stair_room[1]:.2f}" if stair_room else "-"
        stair_txt = f"{stair.width_m:.2f}×{stair.run_m:.2f}" if stair else "-"
        told = ", ".join(sorted({i.room for i in structure_issues(b)})) or "-"
        print(f"{name:34s} {longest:14.2f} {room_txt:>13s} {stair_txt:>11s} "
              f"{len(consistency_check(b, fix=False).violations):10d} {told:>24s}")
    print()
    print("DP against the integer program (HiGHS) on every piece of the optimized casting")
    print(f"{'example':34s} {'pieces':>6s} {'DP cuts':>7s} {'MILP cuts':>9s} {'DP ms':>7s} {'MILP ms':>8s} "
          f"{'half the widest: cuts':>22s} {'panels':>13s} {'ms':>6s}")
    for name, res in results.items():
        p = progs[name]
        lengths = [pc.end_mm - pc.start_mm for pc in res.casting.pieces_optimized]
        t0 = time.perf_counter()
        filler = Filler(p.panels_m)
        dp = [filler.fill_mm(L) for L in lengths]
        t_dp = time.perf_counter() - t0
        t0 = time.perf_counter()
        mi = [fill_layer_milp(L / 1000, p.panels_m) for L in lengths]
        t_mi = time.perf_counter() - t0
        assert [(a.filled_mm, sum(a.counts)) for a in dp] == [(b.filled_mm, sum(b.counts)) for b in mi]
        used = [sum(f.counts[j] for f in dp) for j in range(len(p.panels_m))]
        widest = max(range(len(p.panels_m)), key=lambda j: p.panels_m[j])
        stock = [10 ** 6] * len(used)
        stock[widest] = used[widest] // 2
        t0 = time.perf_counter()
        shared = fill_layers_shared_milp([L / 1000 for L in lengths], p.panels_m, inventory=stock, time_limit_s=20)
        t_sh = time.perf_counter() - t0
        print(f"{name:34s} {len(lengths):6d} {sum(f.is_cut for f in dp):7d} {sum(f.is_cut for f in mi):9d} "
              f"{1000 * t_dp:7.2f} {1000 * t_mi:8.1f} {str(shared.cuts) + ' (' + shared.status + ')':>22s} "
              f"{sum(map(sum, shared.counts)):6d} vs {sum(used):4d} {1000 * t_sh:6.0f}")
    print("\nShared stock: only half as many of the widest panels as the per-piece DP uses; the integer")
    print("program shares that stock across all walls (the DP fills each piece alone) and reports the")
    print("cuts and the whole panels it then needs (against the DP's). A cut layer there may leave up to")
    print("one widest panel to cut, where the DP fills the most length first, so it can need fewer.")


if __name__ == "__main__":
    main()

"""Exercises: how fast the criteria follow an edit, and how fast a class gallery is made (issue 16).

    .venv/bin/python benchmarks/teach.py

Targets of the issue: a structure criteria update under 100 ms after an edit, a masonry arch's
under 1 s, a gallery of 30 submissions under 5 s. Every edit makes a new document (as the
editor does), so no solver result is reused from the cache; "again" is the same document
checked a second time (what a render costs once the check has run).
"""
from __future__ import annotations

import datetime
import shutil
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from timing import median_time  # noqa: E402

from lib.model import Column  # noqa: E402
from lib.teach import (check, clear_caches, gallery_html, grades_csv, load_class, make_submission,  # noqa: E402
                       reference_solution, shipped, write_submission)


def structure_edits(eid: str, n: int = 7):
    """The reference solution with its first added column nudged 1 cm at a time (n new documents)."""
    sol = reference_solution(eid)
    lv = sol.levels[0]
    c = lv.columns[0]
    return [sol.with_level(0, replace(lv, columns=(Column(c.id, c.x + 0.01 * k, c.y),) + lv.columns[1:]))
            for k in range(1, n + 1)]


def masonry_edits(n: int = 5):
    """The M2 arch at t/R 0.104, 0.105, ... (the Make panel's thickness slider)."""
    from lib.solvers.masonry.generators import semicircular_arch
    return [semicircular_arch(12, 5.0, (0.104 + 0.001 * k) * 5.0) for k in range(n)]


def masonry_columns_edits(n: int = 5):
    from lib.solvers.masonry.generators import arch_on_columns
    return [arch_on_columns(column_width_m=0.6 + 0.05 * k, thickness_m=0.3) for k in range(n)]


def time_edits(exercise, docs):
    """(median s, best s) of one check per new document."""
    times = []
    for d in docs:
        t = time.perf_counter()
        check(exercise, d)
        times.append(time.perf_counter() - t)
    times.sort()
    return times[len(times) // 2], times[0]


def class_of(n: int, d: Path) -> None:
    """n submissions over the shipped exercises: students alternate the solution and the start."""
    ids = ["S1", "S2", "S3", "M1", "M2", "M3", "P1", "P2", "P3", "I1", "I2", "I3"]
    t0 = datetime.datetime(2026, 12, 18, 18, 0, tzinfo=datetime.timezone.utc)
    for k in range(n):
        eid = ids[k % len(ids)]
        ex = shipped(eid)
        doc = reference_solution(eid) if k % 3 else ex.start
        write_submission(make_submission(ex, doc, f"student{k:02d}", t0 + datetime.timedelta(minutes=k)), d)


def main() -> None:
    rows = []
    for eid, what in (("S1", "structure S1, 1 storey 18 × 10 m"), ("S3", "structure S3, 1 storey 32 × 18 m")):
        ex = shipped(eid)
        edits = structure_edits(eid)
        med, best = time_edits(ex, edits)
        again = median_time(lambda: check(ex, edits[-1]), 5)[0]
        rows.append((f"{what}: column moved", med, best, again, "< 100 ms"))
    # the largest example building: 4 storeys of building D (Steiner et al. 2016, Table 2), all locks
    from lib.model import load_document
    from lib.teach import make_exercise
    d = load_document((Path(__file__).resolve().parents[1] / "examples/buildings/14_building_D.json").read_bytes())
    ex = make_exercise(d, id="D", title="", brief="", goals={"stable": True, "rules": True, "max_added_columns": 9},
                       locked=["boundary", "projections", "rooms", "stairs", "voids", "openings", "materials"])
    lv = d.levels[0]
    x0, y0, x1, y1 = lv.boundary
    edits = [d.with_level(0, replace(lv, columns=(Column("e", (x0 + x1) / 2 + 0.01 * k, (y0 + y1) / 2),)))
             for k in range(5)]
    med, best = time_edits(ex, edits)
    rows.append(("structure, building D, 4 storeys: column moved", med, best,
                 median_time(lambda: check(ex, edits[-1]), 5)[0], "< 100 ms"))
    # the tab has just run check_building for its own render and hands it over (lib.teach.remember)
    from lib.solvers.structural import check_building
    from lib.teach import remember
    handed = []
    for k in range(5):
        e = d.with_level(0, replace(lv, columns=(Column("e", (x0 + x1) / 2 + 0.01 * k + 0.005, (y0 + y1) / 2),)))
        remember(e, check_building(e))
        t = time.perf_counter()
        check(ex, e)
        handed.append(time.perf_counter() - t)
    handed.sort()
    rows.append(("  the same, the tab's check_building handed over", handed[2], handed[0], float("nan"), "< 100 ms"))
    ex = shipped("M2")
    med, best = time_edits(ex, masonry_edits())
    last = masonry_edits(1)[0]
    check(ex, last)
    rows.append(("masonry M2, 12-voussoir arch: thickness changed", med, best,
                 median_time(lambda: check(ex, last), 5)[0], "< 1 s"))
    ex = shipped("M3")
    med, best = time_edits(ex, masonry_columns_edits())
    rows.append(("masonry M3, arch on columns: column width changed", med, best, float("nan"), "< 1 s"))
    for eid, what in (("P3", "precast P3, 14 rooms: cast as drawn"), ("I3", "irregular I3, 7 rooms: walls read")):
        ex = shipped(eid)
        sol = reference_solution(eid)
        clear_caches()
        med, best, _ = median_time(lambda: (clear_caches(), check(ex, sol)), 3)
        rows.append((what, med, best, median_time(lambda: check(ex, sol), 5)[0], "(none set)"))

    print("Criteria update after an edit (one new document per edit; median and best of the edits, s)\n")
    print(f"{'case':58s} {'median':>8s} {'best':>8s} {'again':>9s}  target")
    for what, med, best, again, target in rows:
        again_s = "" if again != again else f"{again * 1e3:7.3f}ms"
        print(f"{what:58s} {med:8.3f} {best:8.3f} {again_s:>9s}  {target}")

    print("\nClass gallery (cold: every solver cache cleared; load_class + gallery_html + grades_csv)\n")
    print(f"{'submissions':>11s} {'read and checked s':>19s} {'page s':>7s} {'total s':>8s} {'page KB':>8s}  target")
    for n in (10, 30):
        d = Path(tempfile.mkdtemp(prefix="archistat-class-"))
        try:
            class_of(n, d)
            clear_caches()
            t0 = time.perf_counter()
            work = load_class(d)
            t1 = time.perf_counter()
            page = gallery_html(d, entries=work)
            grades_csv(d, entries=work)
            t2 = time.perf_counter()
            print(f"{n:11d} {t1 - t0:19.2f} {t2 - t1:7.2f} {t2 - t0:8.2f} {len(page) / 1024:8.0f}  "
                  f"{'< 5 s' if n == 30 else ''}")
        finally:
            shutil.rmtree(d, ignore_errors=True)


if __name__ == "__main__":
    main()

"""Exchange benchmark: DXF, IFC and panel-schedule export times.

    python benchmarks/exchange.py

Target (the exchange issue): under 1 s per export for the four-storey example and a
25-room precast layout, so that the app's Export answers at once. The papers publish no
export figures. Times are the median and best of 5 runs on a shared two-core machine
(the best run is the cleaner figure); "validate" is ``ifcopenshell.validate`` on the
written file (schema and attribute checks; ``express_rules`` adds the where-rules).
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lib.exchange import export  # noqa: E402
from lib.exchange.ifc import validation_errors  # noqa: E402
from lib.model import Building, Program  # noqa: E402
from lib.solvers.precast.pipeline import generate_layout  # noqa: E402
from timing import median_time  # noqa: E402


def main():
    building = Building.from_json((ROOT / "examples" / "buildings" / "03_block_four_storey.json").read_text())
    program = Program.from_json((ROOT / "examples" / "programs" / "05_three_storey_apartments.json").read_text())
    t = time.perf_counter()
    result = generate_layout(program, time_limit_s=10.0)
    t_layout = time.perf_counter() - t
    layout, casting = result.layout, result.casting
    rooms = len(layout.rooms)
    rows = []
    levels = len(building.levels)
    n_rooms = sum(len(lv.rooms) for lv in building.levels)
    label_b = f"03_block_four_storey ({levels} levels, {n_rooms} rooms)"
    label_p = f"05_three_storey_apartments ({rooms} rooms, {program.storeys} storeys)"
    for label, doc, fmt, opts in ((label_b, building, "dxf", {}), (label_b, building, "ifc", {}),
                                  (label_p, layout, "dxf", {"casting": casting}),
                                  (label_p, layout, "csv", {"casting": casting}),
                                  (label_p, layout, "ifc", {"casting": casting}),
                                  (label_p + " recast", layout, "csv", {})):
        med, best, data = median_time(lambda: export(doc, fmt, **opts))
        rows.append((label, fmt, med, best, len(data)))
    print("Export time (median and best of 5, s); target under 1 s each")
    print(f"{'document':58s} {'format':>6s} {'median s':>8s} {'best s':>7s} {'target s':>8s} {'bytes':>9s}")
    for label, fmt, med, best, size in rows:
        print(f"{label:58s} {fmt:>6s} {med:8.3f} {best:7.3f} {1.0:8.1f} {size:9d}")
    print()
    print(f"(the 25-room layout itself: generate_layout {t_layout:.2f} s, {casting.cuts_optimized} cut panels, "
          f"{sum(casting.panels)} full panels; 'recast' exports the layout without its casting, which casts it "
          f"with its walls in place)")
    ifc = export(building, "ifc")
    med, best, errors = median_time(lambda: validation_errors(ifc), repeat=3)
    t = time.perf_counter()
    full = validation_errors(ifc, express_rules=True)
    t_full = time.perf_counter() - t
    print(f"IFC validation of the four-storey model: {med:.3f} s (best {best:.3f} s), {len(errors)} errors; "
          f"with express rules {t_full:.2f} s, {len(full)} errors")


if __name__ == "__main__":
    main()

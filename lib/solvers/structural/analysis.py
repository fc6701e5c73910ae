"""Whole-building structural check: rules, then grids, loads and feasibility level by level.

The levels are analysed from the top down (§4.4): each level's grid receives the elements and
the loads of the (final) grid of the level above. Result objects are frozen and refer to
elements by id; ``to_dict()`` gives the JSON of the command line's ``check`` verb.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Optional

from lib.model import Building

from .grid import Grid, base_interior_walls, build_grid, grid_spec
from .loads import LevelAnalysis, analyze_grid, carried_loads
from .rules import Violation, consistency_check
from .stabilize import describe_limits, limits


def rounded(v: Optional[float]):
    """A number for the JSON output: rounded to 1e-6, None kept."""
    return None if v is None else round(float(v), 6)



@dataclass(frozen=True)
class LevelResult:
    """One level's final grid and its analysis; ``stages`` holds the grids of Fig. 2."""

    index: int
    grid: Grid
    analysis: LevelAnalysis
    stages: tuple[tuple[str, Grid], ...] = ()
    added: Optional[dict] = None
    status: str = "checked"
    message: str = ""
    reasons: tuple[str, ...] = ()      # plain sentences, one per kind of infeasible element
    stopped: str = ""                  # why the stabilization of an unstable level stopped
    # what the stabilization tried: {"rounds", "bay_grids", "max_added_columns", "chosen"}
    tried: Optional[dict] = None

    @property
    def feasible(self) -> bool:
        return self.analysis.feasible

    @property
    def members(self) -> dict:
        """What this level's grid holds, counted from its members (what a drawing shows).

        ``real_columns`` every real column (``carried_columns`` of them stand under a column
        of the floor above), ``wall_columns``, ``real_beams`` and ``wall_beams`` every beam
        piece between two columns.
        """
        g = self.grid
        return {"real_columns": sum(not c.is_wall for c in g.columns),
                "carried_columns": sum(not c.is_wall and c.origin == "above" for c in g.columns),
                "wall_columns": sum(c.is_wall for c in g.columns),
                "real_beams": sum(b.kind == "real" for b in g.beams),
                "wall_beams": sum(b.kind == "wall" for b in g.beams)}

    def to_dict(self) -> dict:
        g, a = self.grid, self.analysis
        out = {"index": self.index, "feasible": self.feasible,
               "columns": [{"id": c.id, "kind": c.kind, "x": rounded(c.x), "y": rounded(c.y),
                            "load_kN": rounded(w), "capacity_kN": rounded(cap), "feasible": ok}
                           for c, w, cap, ok in zip(g.columns, a.column_load_kN, a.column_capacity_kN,
                                                    a.column_feasible)],
               "beams": [{"id": b.id, "kind": b.kind, "x0": rounded(b.x0), "y0": rounded(b.y0), "x1": rounded(b.x1),
                          "y1": rounded(b.y1), "load_kN": rounded(w), "capacity_kN": rounded(cap), "feasible": ok}
                         for b, w, cap, ok in zip(g.beams, a.beam_load_kN, a.beam_capacity_kN, a.beam_feasible)],
               "slabs": [{"id": s.id, "rect": [rounded(v) for v in s.rect], "load_kN": rounded(w)}
                         for s, w in zip(g.slabs, a.slab_load_kN)]}
        out["members"] = self.members
        if self.reasons:
            out["reasons"] = list(self.reasons)
        if g.notes:
            out["notes"] = list(g.notes)
        if self.added is not None:
            out["added"] = dict(self.added)
            out["status"] = self.status
            if self.message:
                out["message"] = self.message
        if self.tried is not None:
            out["tried"] = dict(self.tried)
        return out


@dataclass(frozen=True)
class CheckResult:
    building: Building                  # the plan after the consistency check's adjustments
    violations: tuple[Violation, ...]
    adjusted: tuple[str, ...]
    levels: tuple[LevelResult, ...]
    seconds: float

    @property
    def feasible(self) -> bool:
        return not self.violations and all(lv.feasible for lv in self.levels)

    def to_dict(self) -> dict:
        return {"feasible": self.feasible, "violations": [v.to_dict() for v in self.violations],
                "adjusted": list(self.adjusted), "levels": [lv.to_dict() for lv in self.levels],
                "seconds": round(self.seconds, 6)}


def level_c_col(building: Building, k: int) -> float:
    lv = building.levels[k]
    return building.materials.C_col_kN if lv.C_col_kN is None else lv.C_col_kN


def analyze_building(building: Building) -> tuple[LevelResult, ...]:
    """Initial grids and their feasibility for every level, top floor first (§4.3–4.5)."""
    base = base_interior_walls(building)
    above = loads = None
    out = []
    for k in reversed(range(len(building.levels))):
        spec = grid_spec(building, k, above, loads, base)
        grid = build_grid(spec)
        c_col = level_c_col(building, k)
        analysis = analyze_grid(grid, building.materials, c_col)
        reasons = () if analysis.feasible else tuple(
            describe_limits(limits(grid, analysis, building.materials), building.materials, c_col))
        out.append(LevelResult(k, grid, analysis, reasons=reasons))
        above, loads = grid, carried_loads(grid, analysis)
    return tuple(sorted(out, key=lambda r: r.index))


def check_building(building: Building, reference_level: int = 0, fix: bool = True) -> CheckResult:
    """Consistency check (§3.3) and structural check (§4) of a building.

    Parameters
    ----------
    building : Building
    reference_level : int
        The level whose outline the others copy when outlines differ.
    fix : bool
        Apply the consistency check's adjustments (True), or only report.

    Returns
    -------
    CheckResult
        ``building`` is the adjusted plan the structure was computed for.
    """
    t0 = time.perf_counter()
    rules = consistency_check(building, reference_level=reference_level, fix=fix)
    levels = analyze_building(rules.building)
    return CheckResult(rules.building, rules.violations, rules.adjusted, levels, time.perf_counter() - t0)

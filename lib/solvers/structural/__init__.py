"""Structure: rules, structural grids, loads and stabilization of masonry plans (Steiner et al. 2016).

Eurographics 2016 / Computer Graphics Forum 35(2), "Integrated Structural-Architectural Design
for Interactive Planning", B. Steiner, E. Mousavian, F. Mehdizadeh Saradj, M. Wimmer,
P. Musialski, doi:10.1111/cgf.12842. Modules follow the paper's sections: ``rules`` (§3.2–3.3),
``grid`` (§4.1, §4.3), ``loads`` (§4.4–4.5), ``stabilize`` and ``optimize`` (§5), ``metrics``
(§6.3.1); ``analysis`` runs the whole check; ``fe`` is the plate-and-member FE check beside
the tributary loads (§6.3.2's cross-check, with PyNite).

>>> from lib.model import Building
>>> b = Building.from_json('{"schema": 1, "levels": [{"id": "L0", "height_m": 3, "boundary": [0, 0, 6, 4]}]}')
>>> r = check_building(b)
>>> r.feasible, round(sum(r.levels[0].analysis.slab_load_kN), 6)
(True, 600.0)
"""
from .analysis import CheckResult, LevelResult, analyze_building, check_building
from .fe import FECheckResult, fe_check
from .grid import Beam, Column, Grid, Slab, build_grid, grid_spec
from .loads import LevelAnalysis, analyze_grid, beta_concentrated, side_load_pieces
from .metrics import SplitMetrics, added_elements, added_members, split_metrics
from .optimize import OptimizeResult, merge_columns, optimize_building, with_added_members
from .rules import RuleParams, RulesResult, Violation, consistency_check
from .stabilize import stabilize_grid

__all__ = ["Beam", "CheckResult", "Column", "FECheckResult", "Grid", "LevelAnalysis", "LevelResult", "OptimizeResult", "RuleParams",
           "RulesResult", "Slab", "SplitMetrics", "Violation", "added_elements", "added_members", "analyze_building", "analyze_grid",
           "beta_concentrated", "build_grid", "check_building", "consistency_check", "fe_check", "grid_spec", "merge_columns",
           "optimize_building", "side_load_pieces", "split_metrics", "stabilize_grid", "with_added_members"]

"""The design questions a sweep asks, one function per design (run on a Dask worker).

Each function takes plain keyword arguments (numbers, file paths) and returns a dict of
plain outputs, so that it pickles by reference and its row prints as JSON.
"""
from __future__ import annotations

import math
from dataclasses import replace

#: Friction coefficient of the arch joints: large enough that sliding never governs, so that
#: the threshold is Heyman's hinge mechanism (no-tension, infinite friction).
ARCH_FRICTION = 100.0

#: Bracket of the bisection on t/R: a semicircular arch of any voussoir count stands at
#: t/R = 0.2 and falls at 0.05 (the continuous arch needs 0.1075).
ARCH_BRACKET = (0.05, 0.2)


def arch_stands(voussoirs: int, t_over_R: float, radius_m: float = 1.0) -> bool:
    """Whether a semicircular arch of ``voussoirs`` equal blocks stands at thickness ratio t/R.

    Parameters
    ----------
    voussoirs : int
        Number of equal voussoirs; radial joints at kπ/N.
    t_over_R : float
        Thickness over mean radius (intrados R − t/2, extrados R + t/2).
    radius_m : float
        Mean radius R, m (the answer does not depend on it: statics scales).

    Notes
    -----
    Feasibility of the masonry tool (``lib.solvers.masonry``, Whiting et al. 2012 §4): an
    equilibrium of the contact forces without tension exists (least total tension by LP below
    1e-6 of the weight), with both springings on the fixed ground block and friction
    :data:`ARCH_FRICTION`.
    """
    from lib.solvers.masonry.analysis import build
    from lib.solvers.masonry.equilibrium import FEASIBLE_TENSION, least_tension
    from lib.solvers.masonry.generators import semicircular_arch
    assembly = semicircular_arch(n=int(voussoirs), radius_m=radius_m, thickness_m=t_over_R * radius_m,
                                 friction=ARCH_FRICTION)
    sys_ = build(assembly)
    least, status = least_tension(sys_)
    if status not in ("optimal", "no_equilibrium"):
        raise RuntimeError(f"the feasibility LP stopped with status {status!r} at t/R = {t_over_R:.6f}")
    return least is not None and least <= FEASIBLE_TENSION * sys_.total_weight


def arch_threshold(voussoirs: int, tolerance: float = 1e-5) -> dict:
    """Least thickness ratio t/R at which a semicircular arch of ``voussoirs`` equal blocks stands.

    Parameters
    ----------
    voussoirs : int
        Number of voussoirs N (at least 2).
    tolerance : float
        Width of the final bisection bracket on t/R.

    Returns
    -------
    dict
        ``{"t_over_R": upper end of the final bracket (an arch that stands), "bisections": k}``.

    Notes
    -----
    Bisection on :func:`arch_stands` over :data:`ARCH_BRACKET`: the arch stands above one
    threshold thickness and falls below it (the hinge mechanism of Heyman's analysis; the
    tests check both sides of the answer). Heyman (1969), *The safety of masonry arches*: the
    continuous semicircular arch needs t/R ≈ 0.1075; N finite voussoirs need slightly less
    (hinges can only form at joints). How much less depends on how far the joints fall from the
    continuous arch's hinges (the crown, and about 54° from it): odd N (no crown joint) usually
    need less than their even neighbours, and few voussoirs give a non-monotone curve
    (N = 6: 0.1041, N = 8: 0.0999).
    """
    n = int(voussoirs)
    if n != voussoirs or n < 2:
        raise ValueError(f"expected a whole number of voussoirs of at least 2, got {voussoirs!r}")
    if not (0 < tolerance < 0.01):
        raise ValueError(f"expected a tolerance between 0 and 0.01, got {tolerance!r}")
    lo, hi = ARCH_BRACKET
    if not arch_stands(n, hi):
        raise ValueError(f"an arch of {n} voussoirs does not stand even at t/R = {hi}")
    if arch_stands(n, lo):
        raise ValueError(f"an arch of {n} voussoirs already stands at t/R = {lo}: below the bracket")
    k = 0
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        if arch_stands(n, mid):
            hi = mid
        else:
            lo = mid
        k += 1
    return {"t_over_R": hi, "bisections": k}


def precast_weight(program_json: str, lam: float, weight: str = "precast", time_limit_s: float = 5.0) -> dict:
    """Cut panels and mean area error of the precast layout of ``program`` at one weight λ.

    Parameters
    ----------
    program_json : str
        A Program document's JSON text.
    lam : float
        The value given to the λ weight named ``weight`` (Liu et al. 2013, eq. 1).
    weight : str
        One of "area", "aspect", "boundary", "precast".
    time_limit_s : float
        Budget of the layout pipeline, s.

    Returns
    -------
    dict
        ``cuts`` (cut panels of the optimized casting), ``cuts_direct``, ``area_error`` (mean
        |a − A|/A over the rooms, A the target scaled to the outline, as the Precast tool reports
        it: ``LayoutResult.area_errors``), ``missing_adjacencies``, ``layout_status``.
    """
    from lib.model import Program
    from lib.solvers.precast.pipeline import generate_layout
    from lib.solvers.precast.layout import area_error_mean_and_worst
    if weight not in ("area", "aspect", "boundary", "precast"):
        raise ValueError(f"expected a weight among area, aspect, boundary, precast; got {weight!r}")
    if not (math.isfinite(lam) and lam >= 0):
        raise ValueError(f"expected a finite weight λ ≥ 0, got {lam!r}")
    prog = Program.from_json(program_json)
    prog = replace(prog, weights=replace(prog.weights, **{weight: float(lam)}))
    res = generate_layout(prog, time_limit_s=time_limit_s)
    c = res.casting
    return {"cuts": c.cuts_optimized if c else None, "cuts_direct": c.cuts_direct if c else None,
            "area_error": round(area_error_mean_and_worst(res.area_errors)[0], 6),
            "missing_adjacencies": len(res.missing_adjacencies), "layout_status": res.status}


def structure_material(building_json: str, C_wall_kN_m2: float, time_limit_s: float = 20.0) -> dict:
    """Feasibility and added members of ``building`` with wall strength ``C_wall_kN_m2``.

    Parameters
    ----------
    building_json : str
        A Building document's JSON text.
    C_wall_kN_m2 : float
        Wall capacity per unit cross-section C_wall, kN/m² (Steiner et al. 2016 §4.5, eq. 6).
    time_limit_s : float
        Budget of the stabilization, s.

    Returns
    -------
    dict
        ``feasible`` (the plan as drawn carries its loads), ``stabilized`` (after adding
        members), ``real_columns``, ``real_beams``, ``wall_columns`` added, ``optimize_status``.
    """
    from lib.model import Building
    from lib.solvers.structural import check_building, optimize_building
    if not (math.isfinite(C_wall_kN_m2) and C_wall_kN_m2 > 0):
        raise ValueError(f"expected a positive, finite C_wall in kN/m², got {C_wall_kN_m2!r}")
    b = Building.from_json(building_json)
    b = replace(b, materials=replace(b.materials, C_wall_kN_m2=float(C_wall_kN_m2)))
    checked = check_building(b)
    opt = optimize_building(b, time_limit_s=time_limit_s)
    t = opt.totals
    return {"feasible": checked.feasible, "stabilized": opt.feasible, "real_columns": t.get("real_columns", 0),
            "real_beams": t.get("real_beams", 0), "wall_columns": t.get("wall_columns", 0),
            "optimize_status": opt.status}

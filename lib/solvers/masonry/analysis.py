"""``analyze(assembly)``: interfaces, penalty forces, torque metric and the feasibility verdict."""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from lib.model import Assembly

from .active_set import closed_form
from .equilibrium import FEASIBLE_TENSION, FN_MINUS, FN_PLUS, FU, FV, assemble, least_tension, solve_analysis_qp
from .geometry import GeometryError, block_shapes
from .infeasibility import tension_energy, torque_metric
from .interfaces import detect_interfaces


class AssemblyError(ValueError):
    """An assembly that cannot be analysed (the message is one plain sentence naming the block)."""


@dataclass(frozen=True)
class InterfaceResult:
    blocks: tuple[str, str]
    points: tuple            # force points, m
    normal: tuple            # from blocks[0] into blocks[1]
    normal_kN: tuple         # net normal force per point, compression positive
    tension_kN: tuple        # f_n- per point
    friction_kN: tuple       # (f_u, f_v) per point
    resultant_kN: tuple      # total force on blocks[1]
    resultant_point: tuple | None  # centre of the normal forces, m (None if they cancel)
    tangents: tuple = ()     # (u, v): the unit directions of friction_kN's two components

    def to_dict(self):
        return {"blocks": list(self.blocks), "points": [list(p) for p in self.points], "normal": list(self.normal),
                "normal_kN": list(self.normal_kN), "tension_kN": list(self.tension_kN),
                "friction_kN": [list(f) for f in self.friction_kN], "resultant_kN": list(self.resultant_kN),
                "resultant_point": None if self.resultant_point is None else list(self.resultant_point)}


@dataclass(frozen=True)
class BlockResult:
    id: str
    support: bool
    volume_m3: float
    weight_kN: float
    centroid: tuple

    def to_dict(self):
        return {"id": self.id, "support": self.support, "volume_m3": self.volume_m3, "weight_kN": self.weight_kN,
                "centroid": list(self.centroid)}


@dataclass(frozen=True)
class AnalysisResult:
    """What ``python -m lib.solvers.masonry analyze`` prints, as fields of the same names.

    ``feasible``: an equilibrium without tension or sliding exists (least total tension below
    1e-6 of the total weight, by LP). ``infeasibility``: y of Eq. (6). ``tension_energy``: the
    Whiting (2009) metric. ``status``: "optimal" or the QP solver's failure, "cancelled" when
    the analysis was stopped. ``feasibility_status``: the least-tension LP's verdict
    ("optimal" when it decided ``feasible``; "user_limit", "error", "no_equilibrium" when
    it could not, and then ``feasible`` is False and ``least_tension_kN`` None).
    """

    feasible: bool
    infeasibility: float
    max_tension_kN: float
    interfaces: tuple
    blocks: tuple
    status: str
    seconds: float
    least_tension_kN: float | None
    tension_energy: float
    total_weight_kN: float
    feasibility_status: str = "optimal"

    def value(self, metric="torque"):
        """The infeasibility in the given metric: y of Eq. (6), or the tension energy (2009)."""
        return self.infeasibility if metric == "torque" else self.tension_energy

    def to_dict(self):
        return {"feasible": self.feasible, "infeasibility": self.infeasibility, "max_tension_kN": self.max_tension_kN,
                "interfaces": [i.to_dict() for i in self.interfaces], "blocks": [b.to_dict() for b in self.blocks],
                "status": self.status, "seconds": self.seconds, "least_tension_kN": self.least_tension_kN,
                "tension_energy": self.tension_energy, "total_weight_kN": self.total_weight_kN,
                "feasibility_status": self.feasibility_status}


def checked_shapes(assembly: Assembly):
    """The blocks' validated shapes (planar convex faces, a support, something to analyse).

    The quick part of :func:`prepare` (0.2 s of its 1.2 CPU-s on the 576-block torus): what a
    document must pass before it is shown; the contacts follow in the background.
    """
    if not isinstance(assembly, Assembly):
        raise AssemblyError(f"expected a lib.model.Assembly, got {type(assembly).__name__}")
    try:
        shapes = block_shapes(assembly)
    except GeometryError as exc:
        raise AssemblyError(str(exc)) from None
    if not any(s.support for s in shapes):
        raise AssemblyError("the assembly has no support block (mark at least one block \"support\": true)")
    if all(s.support for s in shapes):
        raise AssemblyError("every block is a support: there is nothing to analyse")
    return shapes


def prepare(assembly: Assembly, shapes=None):
    """Validated shapes and interfaces of an assembly; raises :class:`AssemblyError`.

    ``shapes``: :func:`checked_shapes`'s output for this assembly when the caller has it.
    """
    shapes = checked_shapes(assembly) if shapes is None else shapes
    try:
        interfaces = detect_interfaces(shapes)
    except GeometryError as exc:
        raise AssemblyError(str(exc)) from None
    _check_connected(assembly, shapes, interfaces)
    return shapes, interfaces


def _check_connected(assembly, shapes, interfaces):
    nb = len(shapes)
    parent = list(range(nb))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    touched = np.zeros(nb, bool)
    for f in interfaces:
        touched[f.a] = touched[f.b] = True
        parent[find(f.a)] = find(f.b)
    index = {s.id: i for i, s in enumerate(shapes)}
    for c in assembly.cables:
        ends = [index[e.block] if e.block is not None else None for e in (c.start, c.end)]
        ids = [e for e in ends if e is not None]
        for i in ids:
            touched[i] = True
        if len(ids) == 2:
            parent[find(ids[0])] = find(ids[1])
        if None in ends and ids:
            shapes_support = [j for j, s in enumerate(shapes) if s.support]
            parent[find(ids[0])] = find(shapes_support[0])
    for i, s in enumerate(shapes):
        if not s.support and not touched[i]:
            raise AssemblyError(f"block {s.id!r} touches no other block (no contact face found)")
    grounded = {find(i) for i, s in enumerate(shapes) if s.support}
    loose = [s.id for i, s in enumerate(shapes) if not s.support and find(i) not in grounded]
    if loose:
        raise AssemblyError(f"block {loose[0]!r} is not connected to any support through contacts")


def build(assembly: Assembly, shapes=None, interfaces=None):
    """The QP system of an assembly (from :func:`prepare`'s output when given)."""
    if shapes is None:
        shapes, interfaces = prepare(assembly)
    return assemble(shapes, interfaces, assembly.cables, assembly.unit_weight_kN_m3, assembly.friction)


class Cancelled(Exception):
    """Raised between the stages of an analysis when its ``cancel`` event is set."""


def checkpoint(cancel, progress=None, fraction=None, message=""):
    """Report progress and stop (raise :class:`Cancelled`) if ``cancel`` is set."""
    if cancel is not None and cancel.is_set():
        raise Cancelled
    if progress is not None and fraction is not None:
        progress(fraction, message)


def cancelled_result(t0, sys_=None):
    """The result of an analysis stopped by its ``cancel`` event: status "cancelled", no forces."""
    blocks = () if sys_ is None else tuple(
        BlockResult(s.id, s.support, float(v), float(v * sys_.unit_weight), tuple(map(float, c)))
        for s, v, c in zip(sys_.shapes, sys_.volumes, sys_.centroids))
    nan = float("nan")
    return AnalysisResult(False, nan, nan, (), blocks, "cancelled", time.perf_counter() - t0, None, nan,
                          nan if sys_ is None else sys_.total_weight)


def analyze(assembly: Assembly, *, time_limit_s: float = 60.0, solver=None, prepared=None, progress=None,
            cancel=None) -> AnalysisResult:
    """Analyse an assembly: penalty forces (Eq. 5), torque metric (Eq. 6), feasibility by LP.

    Parameters
    ----------
    assembly : lib.model.Assembly
    time_limit_s : float
        Wall-clock budget of the QP solve, s.
    prepared : (shapes, interfaces), optional
        The output of :func:`prepare` for this assembly, when the caller already has it.
    progress : callable(fraction, message), optional
    cancel : threading.Event, optional
        Polled between the stages and inside the LP; a set event returns a result with
        status "cancelled" at once.

    Returns
    -------
    AnalysisResult

    Notes
    -----
    Forces are the exact optimum of Eq. (5): the interior-point answer (Clarabel; OSQP if
    it fails) refined by the active-set closed form of Eq. (10) (see :func:`exact_forces`).

    Examples
    --------
    >>> from lib.solvers.masonry.generators import t_shape
    >>> r = analyze(t_shape())
    >>> r.feasible, round(sum(b.weight_kN for b in r.blocks if not b.support), 6)
    (True, 6.6)
    """
    t0 = time.perf_counter()
    sys_ = None
    try:
        checkpoint(cancel, progress, 0.0, "finding the contact faces")
        sys_ = build(assembly, *(prepared or (None, None)))
        checkpoint(cancel, progress, 0.2, "solving the equilibrium QP")
        sol = solver.solve() if solver is not None else solve_analysis_qp(sys_, time_limit_s, cancel)
        if sol.status == "cancelled":
            raise Cancelled
        checkpoint(cancel, progress, 0.6, "least-tension LP (feasibility)")
        return summarize(assembly, sys_, exact_forces(sys_, sol.x), sol.status, t0, cancel=cancel,
                         time_limit_s=max(time_limit_s - (time.perf_counter() - t0), 1.0))
    except Cancelled:
        return cancelled_result(t0, sys_)


def exact_forces(sys_, x):
    """The exact optimum of (5) from OSQP's answer (active-set closed form, ``active_set.py``).

    OSQP stops at a first-order tolerance; along the nearly flat compression directions
    (weight 1 against 1e6 on tension) two such answers can differ by 0.1 kN on the Fig. 9
    arch. The closed form on the refined active set removes that ambiguity.
    """
    if x is None:
        return None
    try:
        f, _, _ = closed_form(sys_, x)
    except (ValueError, np.linalg.LinAlgError, RuntimeError):
        return x
    return f if np.all(np.isfinite(f)) else x


def summarize(assembly, sys_, x, status, t0, least=None, cancel=None, time_limit_s=60.0):
    """The :class:`AnalysisResult` of forces ``x`` (None: the QP failed with ``status``).

    Raises :class:`Cancelled` when ``cancel`` stops the least-tension LP.
    """
    blocks = tuple(BlockResult(s.id, s.support, float(v), float(v * sys_.unit_weight), tuple(map(float, c)))
                   for s, v, c in zip(sys_.shapes, sys_.volumes, sys_.centroids))
    if x is None:
        return AnalysisResult(False, float("nan"), float("nan"), (), blocks, status, time.perf_counter() - t0,
                              None, float("nan"), sys_.total_weight, "not_run")
    y, _, _, _ = torque_metric(sys_, x)
    lstat = "optimal"
    if least is None:
        least, lstat = least_tension(sys_, time_limit_s=time_limit_s, cancel=cancel)
        if lstat == "cancelled":
            raise Cancelled
    feasible = least is not None and least <= FEASIBLE_TENSION * sys_.total_weight
    ifs = []
    for k, f in enumerate(sys_.interfaces):
        s, e = sys_.iface_start[k], sys_.iface_start[k + 1]
        xs = x[4 * s:4 * e].reshape(-1, 4)
        fn = xs[:, FN_PLUS] - xs[:, FN_MINUS]
        P = sys_.points[s:e]
        n, u, v = sys_.normals[s], sys_.us[s], sys_.vs[s]
        R = fn.sum() * n + xs[:, FU].sum() * u + xs[:, FV].sum() * v
        rp = tuple(map(float, (fn[:, None] * P).sum(0) / fn.sum())) if abs(fn.sum()) > 1e-12 * sys_.total_weight else None
        ifs.append(InterfaceResult((sys_.shapes[f.a].id, sys_.shapes[f.b].id), tuple(tuple(map(float, p)) for p in P),
                                   tuple(map(float, n)), tuple(map(float, fn)), tuple(map(float, xs[:, FN_MINUS])),
                                   tuple((float(a), float(b)) for a, b in xs[:, FU:FV + 1]), tuple(map(float, R)), rp,
                                   (tuple(map(float, u)), tuple(map(float, v)))))
    tmax = float(x[FN_MINUS:sys_.n_point_vars:4].max()) if sys_.n_point_vars else 0.0
    return AnalysisResult(bool(feasible), float(y), tmax, tuple(ifs), blocks, status, time.perf_counter() - t0,
                          least, tension_energy(sys_, x), sys_.total_weight, lstat)

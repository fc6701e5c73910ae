"""The tilting table: how far gravity can lean before an assembly falls (issue 17 §2).

Gravity turned by an angle θ toward the azimuth φ (0 = +x, 90° = +y) is
``g = (sin θ cos φ, sin θ sin φ, −cos θ)``. The contacts, the equilibrium matrix and the
friction pyramid do not depend on gravity, only the load vector does
(:func:`equilibrium.gravity_load`), so the model is prepared once and every lean re-uses it
(:class:`TiltTable`). It stands when the least-tension LP finds an equilibrium without
tension or sliding (:func:`equilibrium.least_tension`), as the Masonry tab decides it.

The critical angle comes from one linear program. Forces are homogeneous (cones), so
dividing the equilibrium by cos θ leaves ``A_eq f + t w_h + w_down = 0`` with ``t = tan θ``
and ``w_h`` the load of a unit lateral gravity: the largest ``t`` with a tension-free
equilibrium is the critical lean, and the angles that stand form one interval (a
projection of a convex set), so no angle above it stands again. The LP's answer is then
checked by the feasibility verdict itself, ``tolerance_deg / 2`` on either side; should
either check disagree (the LP failed or stopped short), bisection on the verdict between
the angles checked so far finishes the job, as it did alone before (16 LPs and 16 contact
detections for the two-storey house; ``benchmarks/masonry.py --buildings``).

Choices where the issue is open, each tested:

- The mode is read from the first angle that falls: if friction 100 times larger makes it
  stand there, friction was the limit ("sliding"); if not, the blocks turn about an edge
  ("toppling"). "mixed": friction was the limit, but with that large friction it topples
  within 1° more: both mechanisms are at hand. (The steepest lean with that friction, by
  the same LP, says both at once.)
- The blocks that move first are those of the joints the equilibrium QP loads in tension or
  at the friction limit 1° past the critical angle (as the Masonry tab names them; just past
  it the tension is within the QP's round-off), with every block that rests on them (lying
  above them along the tilted gravity).
- The upper bracket is 89°: a model that stands at 89° reports 89° (practically any
  lean), mode "none".
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from lib.model import Assembly

from .analysis import AssemblyError, build, exact_forces, prepare, summarize
from .equilibrium import (FEASIBLE_TENSION, gravity_load, largest_lateral_load, least_tension, solve_analysis_qp,
                          with_friction)

MAX_TILT_DEG = 89.0
BIG_FRICTION = 100.0


def gravity(tilt_deg: float, azimuth_deg: float = 0.0) -> np.ndarray:
    """The unit vector of gravity tilted by ``tilt_deg`` from −z toward ``azimuth_deg``."""
    t, p = math.radians(tilt_deg), math.radians(azimuth_deg)
    return np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), -math.cos(t)])


def _rotation(theta, phi):
    """The rotation that turns gravity tilted by ``theta`` toward ``phi`` back to −z (rad)."""
    k = np.array([-math.sin(phi), math.cos(phi), 0.0])
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(theta) * K + (1 - math.cos(theta)) * (K @ K)


def tilted(assembly: Assembly, tilt_deg: float, azimuth_deg: float = 0.0) -> Assembly:
    """The assembly turned so that upright gravity acts on it as gravity tilted by ``tilt_deg``
    toward ``azimuth_deg`` acts on the original.

    The same problem posed another way (the table turns, not gravity): the tests analyse it
    as an independent check of :class:`TiltTable`.
    """
    R = _rotation(math.radians(tilt_deg), math.radians(azimuth_deg))

    def turn(p):
        return tuple(float(x) for x in R @ np.array(p, float))

    blocks = tuple(replace(b, vertices=tuple(turn(v) for v in b.vertices)) for b in assembly.blocks)
    cables = tuple(replace(c, start=replace(c.start, point=turn(c.start.point)),
                           end=replace(c.end, point=turn(c.end.point))) for c in assembly.cables)
    return replace(assembly, blocks=blocks, cables=cables, generator=None)


class TiltCancelled(Exception):
    """The ``cancel`` event of :func:`critical_tilt` was set."""


class TiltTable:
    """One assembly set up once (contacts, equilibrium matrix, friction) for every lean of gravity.

    Raises :class:`AssemblyError` when the assembly cannot be analysed.
    """

    def __init__(self, assembly: Assembly):
        self.assembly = assembly
        self.system = build(assembly, *prepare(assembly))
        self._frictions = {assembly.friction: self.system}

    def _base(self, friction=None):
        if friction is None:
            return self.system
        if friction not in self._frictions:
            self._frictions[friction] = with_friction(self.system, friction)
        return self._frictions[friction]

    def leaning(self, tilt_deg: float, azimuth_deg: float = 0.0, friction=None):
        """The equilibrium system under gravity tilted by ``tilt_deg`` toward ``azimuth_deg``."""
        base = self._base(friction)
        return replace(base, w=gravity_load(base, gravity(tilt_deg, azimuth_deg)))

    def stands(self, tilt_deg: float, azimuth_deg: float = 0.0, friction=None, cancel=None) -> bool:
        """Whether a tension-free equilibrium exists under that lean (the least-tension LP)."""
        sys_ = self.leaning(tilt_deg, azimuth_deg, friction)
        least, status = least_tension(sys_, cancel=cancel)
        if status == "cancelled":
            raise TiltCancelled
        if status not in ("optimal", "no_equilibrium"):
            raise AssemblyError(f"the feasibility LP ended with {status} at a tilt of {tilt_deg:.2f}°")
        return least is not None and least <= FEASIBLE_TENSION * sys_.total_weight

    def steepest(self, azimuth_deg: float = 0.0, friction=None, cancel=None, time_limit_s: float = 60.0):
        """The largest lean toward ``azimuth_deg`` with a tension-free equilibrium, by one LP (degrees).

        ``friction``: another coefficient than the assembly's.

        ``atan`` of :func:`equilibrium.largest_lateral_load` toward the azimuth, at most 89°.
        Returns None when the LP gives no answer (it cannot stand upright, or Clarabel
        stopped): the caller then bisects.
        """
        az = math.radians(azimuth_deg)
        t, status = largest_lateral_load(self._base(friction), (math.cos(az), math.sin(az), 0.0),
                                         math.tan(math.radians(MAX_TILT_DEG)), cancel, time_limit_s)
        if status == "cancelled":
            raise TiltCancelled
        return None if t is None else math.degrees(math.atan(t))

    def moving_blocks(self, tilt_deg: float, azimuth_deg: float = 0.0, cancel=None) -> list:
        """The blocks that move first under a lean at which the assembly falls (ids; see the module's notes)."""
        from lib.views.masonry import holding_back
        sys_ = self.leaning(tilt_deg, azimuth_deg)
        sol = solve_analysis_qp(sys_, cancel=cancel)
        if sol.status == "cancelled":
            raise TiltCancelled
        # asked only past an angle that falls, so past the interval that stands: no tension-free
        # equilibrium, and the least-tension LP need not be solved again to say so
        r = summarize(self.assembly, sys_, exact_forces(sys_, sol.x), sol.status, time.perf_counter(),
                      least=math.inf)
        h = holding_back(r, self.assembly.friction)
        moving = list(h.blocks)
        support = {b.id for b in r.blocks if b.support}
        for pair in h.sliding:
            moving += [x for x in pair if x not in support and x not in moving]
        g = gravity(tilt_deg, azimuth_deg)
        z = {b.id: -float(np.dot(b.centroid, g)) for b in r.blocks}     # heights along −g
        grew = True
        while grew:
            grew = False
            for f in r.interfaces:
                a_id, b_id = f.blocks
                for lower, upper in ((a_id, b_id), (b_id, a_id)):
                    if lower in moving and upper not in moving and upper not in support and z[upper] > z[lower]:
                        moving.append(upper)
                        grew = True
        return moving


def stands(assembly: Assembly, tilt_deg: float, azimuth_deg: float = 0.0, friction=None) -> bool:
    """Whether the assembly stands under gravity tilted by ``tilt_deg`` toward ``azimuth_deg``.

    For many angles of one assembly, make one :class:`TiltTable` and ask it instead.
    """
    return TiltTable(assembly).stands(tilt_deg, azimuth_deg, friction)


def critical_tilt(assembly: Assembly, azimuth_deg: float = 0.0, tolerance_deg: float = 0.05, cancel=None,
                  progress=None) -> dict:
    """The largest tilt of gravity toward ``azimuth_deg`` at which the assembly stands.

    Returns
    -------
    dict
        ``critical_tilt_deg``, ``critical_acceleration_g`` (tan of it: the lateral
        acceleration, in g, that the same lean stands for), ``azimuth_deg``, ``mode``
        ("sliding", "toppling", "mixed" or "none"), ``blocks`` (ids moving first) and
        ``seconds``. Raises :class:`AssemblyError` when the assembly does not stand upright,
        :class:`TiltCancelled` when ``cancel`` (a ``threading.Event``, polled between the LP
        solves and inside them) is set. ``progress(fraction, message)`` hears of every solve.

    Notes
    -----
    The angle is :meth:`TiltTable.steepest`'s, confirmed by the verdict at ``tolerance_deg / 2``
    below and above it; where a check disagrees, bisection on the verdict narrows the
    bracket the checks left to ``tolerance_deg``. The answer is the middle of the last
    bracket, so it is within ``tolerance_deg / 2`` of the last angle that stands.

    Examples
    --------
    >>> from lib.solvers.masonry.generators import box_block
    >>> ground = box_block("ground", (-3, -3, -1), (6, 6, 1), support=True)
    >>> a = Assembly((ground, box_block("b", (0, 0, 0), (1, 1, 3))), friction=0.7)
    >>> r = critical_tilt(a, 0.0, 0.05)
    >>> abs(r["critical_tilt_deg"] - 18.435) < 0.05, r["mode"], r["blocks"]
    (True, 'toppling', ['b'])
    """
    t0 = time.perf_counter()
    if not (math.isfinite(azimuth_deg) and math.isfinite(tolerance_deg) and tolerance_deg > 0):
        raise AssemblyError("expected a finite azimuth and a positive tolerance (degrees)")
    expected = 7          # the contacts, upright, the LP, two checks, the LP with large friction, the blocks
    done = [0]

    def tick(message):
        if cancel is not None and cancel.is_set():
            raise TiltCancelled
        done[0] += 1
        if progress is not None:
            progress(min(done[0] / expected, 1.0), message)

    tick("finding the contact faces")
    table = TiltTable(assembly)

    def check(angle, friction=None):
        tick(f"tilt {angle:.2f}°")
        return table.stands(angle, azimuth_deg, friction, cancel)

    if not check(0.0):
        raise AssemblyError("the assembly does not stand upright, so it has no critical tilt")
    tick("steepest lean (one LP)")
    estimate = table.steepest(azimuth_deg, cancel=cancel)
    lo, hi = 0.0, MAX_TILT_DEG
    # the LP's angle checked on either side: each check that agrees narrows the bracket to it
    probes = [] if estimate is None else [estimate - 0.5 * tolerance_deg, estimate + 0.5 * tolerance_deg]
    for angle in probes:
        if lo < angle < hi:
            if check(angle):
                lo = angle
            else:
                hi = angle
    if hi == MAX_TILT_DEG and check(hi):
        return {"critical_tilt_deg": hi, "critical_acceleration_g": math.tan(math.radians(hi)),
                "azimuth_deg": azimuth_deg, "mode": "none", "blocks": [], "seconds": time.perf_counter() - t0}
    while hi - lo > tolerance_deg * (1 + 1e-9):
        expected += 1
        mid = 0.5 * (lo + hi)
        if check(mid):
            lo = mid
        else:
            hi = mid
    # the mode: how far it leans with 100 times the friction (one LP; the verdict's checks at
    # hi and hi + 1° if the LP gives no answer). Not past hi: friction was not the limit.
    tick("steepest lean with large friction")
    big = table.steepest(azimuth_deg, BIG_FRICTION, cancel)
    further = min(hi + 1.0, MAX_TILT_DEG)
    if big is None:
        mode = ("sliding" if check(further, BIG_FRICTION) else "mixed") if check(hi, BIG_FRICTION) else "toppling"
    else:
        mode = "toppling" if big < hi else "mixed" if big < further else "sliding"
    tick("the blocks that move first")
    blocks = table.moving_blocks(min(hi + 1.0, MAX_TILT_DEG), azimuth_deg, cancel)   # clearly falling
    angle = 0.5 * (lo + hi)
    return {"critical_tilt_deg": angle, "critical_acceleration_g": math.tan(math.radians(angle)),
            "azimuth_deg": azimuth_deg, "mode": mode, "blocks": blocks, "seconds": time.perf_counter() - t0}

"""The tilting table: how far gravity can lean before an assembly falls (issue 17 §2).

Gravity turned by an angle θ toward the azimuth φ (0 = +x, 90° = +y), that is
``g = (sin θ cos φ, sin θ sin φ, −cos θ)``, is the same problem as the assembly turned by θ
about the horizontal axis ``k = (−sin φ, cos φ, 0)`` under upright gravity, so the tilted
model is analysed by the tool's own equilibrium: it stands when the least-tension LP finds
an equilibrium without tension or sliding (:func:`equilibrium.least_tension`). The critical
angle is found by bisection on that verdict, between an angle that stands and one that
falls, to ``tolerance_deg``.

Choices where the issue is open, each tested:

- The mode is read from the first angle that falls: if friction 100 times larger makes it
  stand there, friction was the limit ("sliding"); if not, the blocks turn about an edge
  ("toppling"). "mixed": friction was the limit, but with that large friction it topples
  within 1° more: both mechanisms are at hand.
- The blocks that move first are those of the joints the equilibrium QP loads in tension or
  at the friction limit 1° past the critical angle (as the Masonry tab names them; just past
  it the tension is within the QP's round-off), with every block that rests on them (lying
  above them along the tilted gravity).
- The upper bracket starts at 89°: a model that stands at 89° reports 89° (practically any
  lean), mode "none".
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from lib.model import Assembly

from .analysis import AssemblyError, analyze, build, prepare
from .equilibrium import FEASIBLE_TENSION, least_tension

MAX_TILT_DEG = 89.0
BIG_FRICTION = 100.0


def _rotation(theta, phi):
    """The rotation that turns gravity tilted by ``theta`` toward ``phi`` back to −z (rad)."""
    k = np.array([-math.sin(phi), math.cos(phi), 0.0])
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(theta) * K + (1 - math.cos(theta)) * (K @ K)


def tilted(assembly: Assembly, tilt_deg: float, azimuth_deg: float = 0.0) -> Assembly:
    """The assembly turned so that upright gravity acts on it as gravity tilted by ``tilt_deg``
    toward ``azimuth_deg`` acts on the original."""
    R = _rotation(math.radians(tilt_deg), math.radians(azimuth_deg))

    def turn(p):
        return tuple(float(x) for x in R @ np.array(p, float))

    blocks = tuple(replace(b, vertices=tuple(turn(v) for v in b.vertices)) for b in assembly.blocks)
    cables = tuple(replace(c, start=replace(c.start, point=turn(c.start.point)),
                           end=replace(c.end, point=turn(c.end.point))) for c in assembly.cables)
    return replace(assembly, blocks=blocks, cables=cables, generator=None)


def stands(assembly: Assembly, tilt_deg: float, azimuth_deg: float = 0.0, friction=None) -> bool:
    """Whether the assembly stands under gravity tilted by ``tilt_deg`` toward ``azimuth_deg``."""
    a = tilted(assembly, tilt_deg, azimuth_deg)
    if friction is not None:
        a = replace(a, friction=friction)
    sys_ = build(a, *prepare(a))
    least, status = least_tension(sys_)
    if status not in ("optimal", "no_equilibrium"):
        raise AssemblyError(f"the feasibility LP ended with {status} at a tilt of {tilt_deg:.2f}°")
    return least is not None and least <= FEASIBLE_TENSION * sys_.total_weight


def _moving_blocks(assembly, tilt_deg, azimuth_deg):
    from lib.views.masonry import holding_back
    a = tilted(assembly, tilt_deg, azimuth_deg)
    r = analyze(a)
    h = holding_back(r, a.friction)
    moving = list(h.blocks)
    support = {b.id for b in r.blocks if b.support}
    for pair in h.sliding:
        moving += [x for x in pair if x not in support and x not in moving]
    z = {b.id: b.centroid[2] for b in r.blocks}     # heights in the turned model: along −g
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


class TiltCancelled(Exception):
    """The ``cancel`` event of :func:`critical_tilt` was set."""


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
        solves) is set. ``progress(fraction, message)`` hears of every bisection step.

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
    steps = max(1, math.ceil(math.log2(MAX_TILT_DEG / tolerance_deg))) if tolerance_deg > 0 else 1
    done = [0]

    def check(angle, friction=None):
        if cancel is not None and cancel.is_set():
            raise TiltCancelled
        done[0] += 1
        if progress is not None:
            progress(min(done[0] / (steps + 4), 1.0), f"tilt {angle:.2f}°")
        return stands(assembly, angle, azimuth_deg, friction)

    if not (math.isfinite(azimuth_deg) and math.isfinite(tolerance_deg) and tolerance_deg > 0):
        raise AssemblyError("expected a finite azimuth and a positive tolerance (degrees)")
    if not check(0.0):
        raise AssemblyError("the assembly does not stand upright, so it has no critical tilt")
    lo, hi = 0.0, MAX_TILT_DEG
    if check(hi):
        return {"critical_tilt_deg": hi, "critical_acceleration_g": math.tan(math.radians(hi)),
                "azimuth_deg": azimuth_deg, "mode": "none", "blocks": [], "seconds": time.perf_counter() - t0}
    while hi - lo > tolerance_deg:
        mid = 0.5 * (lo + hi)
        if check(mid):
            lo = mid
        else:
            hi = mid
    if check(hi, BIG_FRICTION):
        mode = "sliding" if check(min(hi + 1.0, MAX_TILT_DEG), BIG_FRICTION) \
            else "mixed"
    else:
        mode = "toppling"
    blocks = _moving_blocks(assembly, min(hi + 1.0, MAX_TILT_DEG), azimuth_deg)   # clearly falling
    angle = 0.5 * (lo + hi)
    return {"critical_tilt_deg": angle, "critical_acceleration_g": math.tan(math.radians(angle)),
            "azimuth_deg": azimuth_deg, "mode": mode, "blocks": blocks, "seconds": time.perf_counter() - t0}

"""Tension-only cables (§7, Eq. 16).

The equilibrium rows of cables are assembled in ``equilibrium.assemble``: each cable carries
``f_t = f_t- - f_t+`` along ``ê_t = (p1 - p0)/|p1 - p0|`` (tension pulls its two ends
together), compression ``f_t+`` is weighted 1e6 like block tension, its weight ``ρ_c L``
goes half to each end, and blocks hanging from cables get three virtual torques weighted
1e6 (Fig. 8). The structural gradient with respect to the end points is returned by
``gradient(a).cables[c] = (∂y/∂p0, ∂y/∂p1)``.

Choice: a cable is a two-force member between two blocks (or a block and the ground); the
paper's cable-to-cable joints are not in the Assembly document.
"""
from __future__ import annotations

from .analysis import AssemblyError, build
from .equilibrium import OsqpSolver


def cable_tensions(assembly):
    """Axial force of every cable in the penalty solution, kN (tension positive), keyed by id."""
    sys_ = build(assembly)
    sol = OsqpSolver(sys_).solve()
    if sol.x is None:
        raise AssemblyError(f"the equilibrium QP did not solve ({sol.status})")
    x = sol.x
    return {c.id: float(x[col + 1] - x[col]) for c, col in zip(sys_.cables, sys_.cable_cols)}

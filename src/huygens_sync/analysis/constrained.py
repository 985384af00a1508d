"""Modally constrained single-degree-of-freedom systems (Secs. 4.6, 5.3).

Rigid, massless, frictionless constraints force the system to move along one direction d,
x = d·s.  The constrained system is a fixed-pivot clock in s with

    m_s = dᵀM_x d,   c_s = 2 sin γ_pend dᵀC_x d,   k_s = dᵀK_x d,
    Δṡ = Δv Σ_i |d_i| (I_i/I) / m_s      (all escapements fire together when s = 0),

so Eq. (8) with sin γ_s = (c_s/2m_s)/√(k_s/m_s) gives its steady peak speed, and the
*constrained velocity components* are d times that speed, divided by the reference v_P.
They do not depend on the length of d.  Along a clocklike modal vector they approximate the
synchronized steady state (Fig. 6); the direction of Δẋ and the half-way direction show how
sensitive that approximation is to the direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..system.assemble import AssembledSystem
from ..system.reference import limit_cycle_speed


@dataclass(frozen=True)
class ConstrainedMotion:
    """The steady state of the system constrained to one direction.

    Attributes
    ----------
    direction : ndarray, shape (n,)
        d, as given.
    sin_gamma : float
        sin γ_s of the constrained system (inf where it has no stiffness).
    velocity : ndarray or None, shape (n,)
        Peak velocity components {v_P(d)}_x / v_P (Eq. 8 applied to s); None when the
        constrained system has no limit cycle (no pendulum motion along d, or overdamped).
    """

    direction: np.ndarray
    sin_gamma: float
    velocity: np.ndarray | None

    def pendulum_speeds(self, assembled: AssembledSystem) -> np.ndarray | None:
        """|constrained velocity| of each pendulum, in units of v_P; None without a limit cycle."""
        if self.velocity is None:
            return None
        return np.abs(self.velocity[list(assembled.pendulum_index)])


def constrained_motion(assembled: AssembledSystem, direction: np.ndarray) -> ConstrainedMotion:
    """Constrain ``assembled`` to move along ``direction`` and solve its limit cycle."""
    d = np.asarray(direction, dtype=float)
    if d.shape != (assembled.size,) or not np.isfinite(d).all() or not d.any():
        raise ValueError(f"direction must be {assembled.size} finite numbers, not all zero")
    mass, damping, stiffness, impulses = assembled.dimensionless()
    sin_gamma_ref = assembled.reference_clock.sin_gamma
    m_s, c_s, k_s = (float(d.dot(matrix.dot(d))) for matrix in (mass, damping, stiffness))
    c_s *= 2.0 * sin_gamma_ref
    sin_gamma = (c_s / (2.0 * m_s)) / math.sqrt(k_s / m_s) if k_s > 0 else math.inf
    kick = sum(abs(d[p]) * impulses[i, p] for i, p in enumerate(assembled.pendulum_index))   # I_i / I
    if kick == 0.0 or not sin_gamma < 1.0:
        return ConstrainedMotion(direction=d, sin_gamma=sin_gamma, velocity=None)
    peak = limit_cycle_speed(kick / m_s, sin_gamma) / limit_cycle_speed(1.0, sin_gamma_ref)
    return ConstrainedMotion(direction=d, sin_gamma=sin_gamma, velocity=d * peak)


def halfway_direction(first: np.ndarray, second: np.ndarray, assembled: AssembledSystem) -> np.ndarray:
    """The direction half-way between two directions (each M_x-normalised first; Fig. 6)."""
    mass = assembled.dimensionless()[0]
    unit = [v / math.sqrt(v @ mass @ v) for v in (np.asarray(first, float), np.asarray(second, float))]
    return unit[0] + unit[1]

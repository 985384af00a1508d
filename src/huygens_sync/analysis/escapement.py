"""The related dissipationless nonlinear system: what a firing does to each mode (Sec. 4.4).

In unit-normalised normal coordinates the impulse/momentum balance is solved by
``Δẇ = Xᵀ q_x Δv`` (Eq. 14): firing escapement i alone (for a positive crossing) changes
mode k's velocity by X[x_i, k]·I_i/I.  Simultaneous firings add (Eq. 15's summed q):
*same direction* is the sum over all escapements, *opposite direction* (two clocks) is
clock 1's minus clock 2's.  In x-coordinates the same firing changes the velocities by
``Δẋ = M_x⁻¹ q_x Δv``, the change-in-velocity vector of Figs. 4-6.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..system.assemble import AssembledSystem
from .modes import UndampedModes


@dataclass(frozen=True)
class VelocityChanges:
    """Modal velocity changes per Δv (Eq. 14, unit-normalised modes).

    Attributes
    ----------
    single : ndarray, shape (N, n)
        Row i: escapement i firing alone, positive crossing.
    same : ndarray, shape (n,)
        All escapements firing together in the same direction.
    opposite : ndarray or None, shape (n,)
        Two clocks firing together in opposite directions (clock 1 positive); None unless
        there are exactly two clocks.
    """

    single: np.ndarray
    same: np.ndarray
    opposite: np.ndarray | None


def modal_velocity_changes(assembled: AssembledSystem, modes: UndampedModes) -> VelocityChanges:
    """Eq. (14) for every escapement alone and for simultaneous firings."""
    impulses = assembled.dimensionless()[3]
    single = impulses @ modes.vectors
    opposite = single[0] - single[1] if assembled.n_clocks == 2 else None
    return VelocityChanges(single=single, same=single.sum(axis=0), opposite=opposite)


def velocity_change_direction(assembled: AssembledSystem, clock: int = 0) -> np.ndarray:
    """Δẋ / Δv = M_x⁻¹ q_x for escapement ``clock`` (0-based) firing alone, positive crossing."""
    mass, _, _, impulses = assembled.dimensionless()
    return np.linalg.solve(mass, impulses[clock])

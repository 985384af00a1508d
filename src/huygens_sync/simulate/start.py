"""Initial states for a simulation, as z = (q, q̇) in SI units.

Three ways to start, all expressed through the system's named coordinates:

* :func:`state_from_initial`: the ``[initial]`` table of a system file;
* :func:`mode_start`: zero displacements, velocities along undamped mode K (the paper's
  Sec. 7.2 starts), with a chosen energy;
* :func:`phase_start`: every pendulum on the reference limit cycle at a chosen phase, cases
  and support at rest — the default, with the clocks 18° apart.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..analysis.modes import undamped_modes
from ..analysis.reference import ReferenceClock
from ..system.assemble import AssembledSystem
from ..system.params import InitialState, InvalidSystemError, check_number

DEFAULT_PHASE_STEP_DEG = 18.0
"""Default start: clock k is (k − 1)·18° ahead of clock 1 on the reference limit cycle."""


def state_from_initial(initial: InitialState, assembled: AssembledSystem) -> np.ndarray:
    """z from displacements and velocities keyed by coordinate name (absent ones are zero)."""
    try:
        q0, v0 = initial.vectors(assembled.coordinates)
    except InvalidSystemError as error:
        raise error.within("initial") from None
    return np.concatenate([q0, v0])


def mode_start(assembled: AssembledSystem, reference: ReferenceClock, mode: int, *,
               energy: float = 1.0) -> np.ndarray:
    """Zero displacements and velocities along undamped mode ``mode`` (1-based, Eq. 12).

    ``energy`` is the kinetic energy per clock in units of the reference clock's limit-cycle
    energy ½ m(1+α) v_P², so ``energy=1`` starts the system as energetic as N clocks on
    their limit cycles.
    """
    size = assembled.size
    if isinstance(mode, bool) or not isinstance(mode, (int, np.integer)) or not 1 <= mode <= size:
        raise InvalidSystemError("start_mode", f"must be a mode number from 1 to {size}, got {mode!r}")
    energy = check_number("energy", energy, minimum=0.0, strict=True)
    vector = undamped_modes(assembled).vectors[:, mode - 1]   # x′M_x x = 1, M_x = M/[m(1+α)]
    velocity = reference.v_P * math.sqrt(energy * assembled.n_clocks) * vector
    return np.concatenate([np.zeros(size), velocity])


def phase_start(assembled: AssembledSystem, reference: ReferenceClock,
                phases_deg: Sequence[float] | None = None) -> np.ndarray:
    """Pendulum k at phase φ_k of the reference limit cycle: x = x_A sin φ, ẋ = v_P cos φ.

    Phase 0 is a crossing with positive velocity, as in the diagnostics.  ``None`` gives
    φ_k = (k − 1)·18°: near in phase, so that a run shows where the clocks go from there.
    """
    clocks = assembled.n_clocks
    if phases_deg is None:
        phases_deg = [DEFAULT_PHASE_STEP_DEG * k for k in range(clocks)]
    if len(phases_deg) != clocks:
        raise InvalidSystemError("phases", f"needs one phase per clock ({clocks}), got {len(phases_deg)}")
    z = np.zeros(2 * assembled.size)
    for index, phase in zip(assembled.pendulum_index, np.radians(phases_deg)):
        z[index] = reference.x_A * math.sin(phase)
        z[assembled.size + index] = reference.v_P * math.cos(phase)
    return z

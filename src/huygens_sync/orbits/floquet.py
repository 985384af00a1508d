"""Floquet multipliers of a locked state from its monodromy matrix.

The monodromy M over one period maps a perturbation of the section state to its image one
period later.  Its eigenvalues are 1, for the shift along the orbit (the flow direction f is
mapped to itself: the trivial multiplier), and the 2n − 1 non-trivial *Floquet multipliers*.
The trivial one is removed exactly, not by picking the eigenvalue nearest 1: with an
orthonormal basis Q of the complement of f, ``Qᵀ M Q`` has precisely the other eigenvalues
(M is block-triangular in the basis (f, Q)).  This is done in scaled units (displacements
over x_A, velocities over v_P), where the matrix is well conditioned.

A free support (stiffness 0) can be moved bodily without changing anything: that gives a
further multiplier of exactly 1 (two, in a Jordan block, when nothing damps the system's
momentum to the ground).  These *neutral* multipliers are listed but left out of the
spectral radius and of the stability verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..system.params import System

NEUTRAL_TOLERANCE = 1e-6
"""A free support's symmetry multipliers are 1 within this (a Jordan pair splits by √ε)."""


@dataclass(frozen=True)
class Multipliers:
    """The non-trivial Floquet multipliers of an orbit.

    Attributes
    ----------
    values : ndarray of complex, shape (2n − 1,)
        By modulus, largest first.
    neutral : int
        How many of them are a free support's symmetries (exactly 1; see the module docstring).
    spectral_radius : float
        Largest modulus among the others (0 if there are none).
    """

    values: np.ndarray
    neutral: int
    spectral_radius: float

    @property
    def stable(self) -> bool:
        """Every non-neutral multiplier inside the unit circle."""
        return self.spectral_radius < 1.0

    @property
    def others(self) -> np.ndarray:
        """The non-neutral multipliers, by modulus."""
        return np.delete(self.values, self._neutral_positions())

    def _neutral_positions(self) -> list[int]:
        order = np.argsort(np.abs(self.values - 1.0), kind="stable")
        return sorted(order[: self.neutral].tolist())

    def efolding_periods(self) -> float:
        """Periods for the slowest non-neutral perturbation to change by a factor e: −1/ln ρ
        when stable (it decays), 1/ln ρ when unstable (it grows); inf at ρ = 1."""
        rho = self.spectral_radius
        if rho == 0.0:
            return 0.0
        log = math.log(rho)
        return math.inf if log == 0.0 else 1.0 / abs(log)


def symmetries(system: System) -> int:
    """How many neutral multipliers the system's symmetries give: 0 on a fixed or sprung
    support; 1 on a free one (translation); 2 if nothing damps the momentum either."""
    support = system.support
    if support is None or support.stiffness != 0.0:
        return 0
    undamped = support.damping == 0.0 and all(
        c.pendulum.c_air == 0.0 and (c.case is None or c.case.c_air == 0.0) for c in system.clocks)
    return 2 if undamped else 1


def floquet_multipliers(monodromy: np.ndarray, flow_direction: np.ndarray, scale: np.ndarray, *,
                        symmetric: int = 0) -> Multipliers:
    """The 2n − 1 non-trivial multipliers of ``monodromy`` (flow direction f removed).

    Parameters
    ----------
    monodromy : ndarray, shape (2n, 2n)
        ∂z(T)/∂z(0) from a section state z on the orbit, SI units.
    flow_direction : ndarray, shape (2n,)
        f = A z at that state.
    scale : ndarray, shape (2n,)
        Units in which the state is well scaled (x_A, v_P).
    symmetric : int
        Neutral multipliers to expect (:func:`symmetries`); those nearest 1, if within
        :data:`NEUTRAL_TOLERANCE` of it, are counted as neutral.
    """
    scaled = monodromy * (1.0 / scale)[:, None] * scale[None, :]
    f = flow_direction / scale
    basis, _ = np.linalg.qr(np.column_stack([f, np.eye(len(f))]))
    complement = basis[:, 1:]
    values = np.linalg.eigvals(complement.T @ scaled @ complement)
    values = values[np.argsort(-np.abs(values), kind="stable")]
    distance = np.sort(np.abs(values - 1.0))
    neutral = int(np.count_nonzero(distance[:symmetric] <= NEUTRAL_TOLERANCE)) if symmetric else 0
    result = Multipliers(values=values, neutral=neutral, spectral_radius=0.0)
    others = result.others
    rho = float(np.abs(others).max()) if len(others) else 0.0
    return Multipliers(values=values, neutral=neutral, spectral_radius=rho)

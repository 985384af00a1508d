"""Assemble M, C, K and the escapement impulse vectors of any clock system.

The matrices come from the kinetic energy, the potential energy and Rayleigh's dissipation
function of the rigid bodies, in small angles.  Each body contributes through the row vector
that maps the coordinate velocities to its absolute horizontal velocity (``a``) and to its
rotation rate (``b``)::

    T = ½ Σ m (a·q̇)² + J (b·q̇)²           ->  M = Σ m aaᵀ + J bbᵀ
    R = ½ Σ c (d·q̇)²                      ->  C = Σ c ddᵀ
    V = ½ Σ (m g · depth) θ² + ½ k y²     ->  K

With r = (o + e)/e_case and s = e/e_case the pendulum's mass centre moves at
ẏ + ẋ + r u̇ and turns at ẋ/e + u̇/e_case; this gives Eq. (11) for one clock without a case,
Eq. (15) for two, and Eqs. (16)-(17) with the errata of the paper notes (m_jj gains
m_i α_i s², c_j3 = c_air i · r + c_air j).

The escapement impulse I acts between the pendulum and the case point level with the
pendulum's mass centre; the two virtual displacements differ by δx only, so the generalized
impulse is I in the pendulum's own row (Eq. 5, q of Eqs. 15-16).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from .params import InvalidSystemError, Pendulum, System
from .reference import ReferenceClock, reference_clock


MAX_MASS_CONDITION = 1e12
"""Largest condition number of M accepted: beyond it the undamped modes lose their accuracy,
and near 1e16 M is no longer positive definite in float64 (lengths or masses of a system
many orders of magnitude apart)."""


@dataclass(frozen=True)
class AssembledSystem:
    """The linear matrices and impulse vectors of a system (SI units).

    Between firings ``M q̈ + C q̇ + K q = 0``; when pendulum ``i`` crosses zero its escapement
    changes the velocities by ``M⁻¹ impulses[i] · sign(ẋ_i⁻)`` (Eqs. 4-5).

    Attributes
    ----------
    coordinates : tuple of str
        ``x1 … xN`` (pendulums), ``u<k>`` for each clock k with a case, ``y`` if the
        support moves.
    mass, damping, stiffness : ndarray, shape (n, n)
        M (kg), C (N·s/m), K (N/m).
    impulses : ndarray, shape (N, n)
        Row i: the generalized impulse (N·s) of escapement i for a positive crossing.
    pendulum_index : tuple of int
        Position of each pendulum coordinate ``x_i`` in ``coordinates``.
    pendulum_stiffness : ndarray, shape (n, n)
        The pendulums' share of K (N/m): ``½ qᵀ pendulum_stiffness q`` is the potential energy
        of the pendulums' own swing (their weight, raised by their rotation).
    momentum : ndarray, shape (n,)
        Total horizontal momentum is ``momentum · q̇`` (kg); it is a free invariant of the
        impulses only when the support moves.
    reference : Pendulum
        The average pendulum used to make the matrices dimensionless.
    gravity : float
        m/s².
    """

    coordinates: tuple[str, ...]
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    impulses: np.ndarray
    pendulum_index: tuple[int, ...]
    pendulum_stiffness: np.ndarray
    momentum: np.ndarray
    reference: Pendulum
    gravity: float
    moving_support: bool

    @cached_property
    def reference_clock(self) -> ReferenceClock:
        """The reference clock (Eqs. 3, 8, 9) of :attr:`reference`: every ratio's unit, computed once."""
        return reference_clock(self.reference, self.gravity)

    @cached_property
    def state_matrix(self) -> np.ndarray:
        """A of ż = A z, z = (q, q̇), between firings (1/s); computed once, read-only."""
        return _state_matrix(self)

    @cached_property
    def state_eigen(self) -> tuple[np.ndarray, np.ndarray]:
        """Eigenvalues (1/s) and eigenvectors of :attr:`state_matrix`, computed once (the
        damped modes and the simulator's step both need them); read-only."""
        values, vectors = np.linalg.eig(self.state_matrix)
        values.flags.writeable = vectors.flags.writeable = False
        return values, vectors

    @property
    def n_clocks(self) -> int:
        return len(self.pendulum_index)

    @property
    def size(self) -> int:
        return len(self.coordinates)

    def dimensionless(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """M_x, C_x, K_x and q_x of Eqs. (4)-(5): divided by m(1+α), c_pivot + c_air, mg/e and I.

        In these units, with time in 1/ω_n pend, the motion is
        ``M_x ẍ + 2 sin γ_pend C_x ẋ + K_x x = 0`` and a firing changes ``ẋ`` by
        ``M_x⁻¹ q_x Δv``.  Computed once; the arrays are read-only.
        """
        return self._dimensionless

    @cached_property
    def _dimensionless(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        p = self.reference
        matrices = (self.mass / (p.mass * (1.0 + p.alpha)),
                    self.damping / (p.c_pivot + p.c_air),
                    self.stiffness / (p.mass * self.gravity / p.length),
                    self.impulses / p.impulse)
        for matrix in matrices:
            matrix.flags.writeable = False
        return matrices


def coordinate_names(system: System) -> tuple[str, ...]:
    """Names in order: pendulums ``x1…xN``, cases ``u<k>`` (only clocks with one), ``y``."""
    names = [f"x{k}" for k in range(1, system.n_clocks + 1)]
    names += [f"u{k}" for k, clock in enumerate(system.clocks, start=1) if clock.case is not None]
    if system.support is not None:
        names.append("y")
    return tuple(names)


@lru_cache(maxsize=256)
def assemble(system: System) -> AssembledSystem:
    """Assemble the matrices of ``system`` from its energies (see the module docstring).

    Systems are immutable and the matrices read-only, so the result is cached: analysis and
    simulation of one system share one assembly.
    """
    names = coordinate_names(system)
    index = {name: i for i, name in enumerate(names)}
    n = len(names)
    g = system.gravity
    mass, damping, stiffness, pendulum_stiffness = (np.zeros((n, n)) for _ in range(4))
    momentum = np.zeros(n)
    impulses = np.zeros((system.n_clocks, n))

    def unit(name: str) -> np.ndarray:
        v = np.zeros(n)
        if name in index:
            v[index[name]] = 1.0
        return v

    support = unit("y")  # zero vector on a fixed support
    for k, clock in enumerate(system.clocks, start=1):
        pend, case = clock.pendulum, clock.case
        x = unit(f"x{k}")
        if case is None:
            case_velocity = support            # pendulum pivot rides on the support
            case_turn = np.zeros(n)
            pivot_depth_factor = 1.0           # r: mass-centre level point of the case
        else:
            u = unit(f"u{k}")
            case_velocity = support + u
            case_turn = u / case.length
            pivot_depth_factor = (case.offset + pend.length) / case.length
            # The case: translation, rotation, hanging weight, pivot and air dampers.
            j_case = case.mass * case.alpha * case.length**2
            mass += _dyad(case.mass, case_velocity) + _dyad(j_case, case_turn)
            stiffness += _dyad(case.mass * g * case.length, case_turn)
            stiffness += _dyad(pend.mass * g * case.offset, case_turn)
            damping += _dyad(case.c_pivot, u) + _dyad(case.c_air, case_velocity)
            momentum += case.mass * case_velocity
        # The pendulum: absolute velocity ẏ + ẋ + r u̇, rotation ẋ/e + u̇/e_case.
        velocity = support + x + pivot_depth_factor * (case_velocity - support)
        turn = x / pend.length + case_turn
        j_pend = pend.mass * pend.alpha * pend.length**2
        mass += _dyad(pend.mass, velocity) + _dyad(j_pend, turn)
        pendulum_stiffness += _dyad(pend.mass * g * pend.length, turn)
        damping += _dyad(pend.c_pivot, x) + _dyad(pend.c_air, velocity)
        momentum += pend.mass * velocity
        impulses[k - 1] = pend.impulse * x

    stiffness += pendulum_stiffness
    if system.support is not None:
        mass += _dyad(system.support.mass, support)
        stiffness += _dyad(system.support.stiffness, support)
        damping += _dyad(system.support.damping, support)
        momentum += system.support.mass * support

    smallest, largest = np.linalg.eigvalsh(mass)[[0, -1]]
    if not smallest * MAX_MASS_CONDITION >= largest:
        raise InvalidSystemError("", f"masses, inertias and lengths too disparate: the mass matrix's condition "
                                     f"number {largest / smallest if smallest > 0 else np.inf:.3g} exceeds "
                                     f"{MAX_MASS_CONDITION:g}")
    for array in (mass, damping, stiffness, pendulum_stiffness, impulses, momentum):
        array.flags.writeable = False
    return AssembledSystem(
        coordinates=names, mass=mass, damping=damping, stiffness=stiffness, impulses=impulses,
        pendulum_index=tuple(index[f"x{k}"] for k in range(1, system.n_clocks + 1)),
        pendulum_stiffness=pendulum_stiffness,
        momentum=momentum, reference=system.reference_pendulum, gravity=g,
        moving_support=system.support is not None,
    )


def _dyad(weight: float, row: np.ndarray) -> np.ndarray:
    """weight · row rowᵀ: one body's term of M, C or K (see the module docstring)."""
    return (weight * row)[:, None] * row


def state_matrix(assembled: AssembledSystem) -> np.ndarray:
    """The first-order matrix A of ż = A z, z = (q, q̇), between firings (1/s); read-only."""
    return assembled.state_matrix


def _state_matrix(assembled: AssembledSystem) -> np.ndarray:
    n = assembled.size
    matrix = np.zeros((2 * n, 2 * n))
    matrix[:n, n:] = np.eye(n)
    matrix[n:] = -np.linalg.solve(assembled.mass, np.hstack([assembled.stiffness, assembled.damping]))
    matrix.flags.writeable = False
    return matrix

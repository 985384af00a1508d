"""The exact flow between firings: ż = A z, z = (q, q̇), solved by the matrix exponential.

Between escapement firings the clock system is linear (Eq. 4 without the impulses), so its
motion over a time s is ``z(s) = exp(A s) z(0)`` exactly.  The simulator uses the exponential
in two forms, both exact to round-off:

* precomputed maps ``Φ_j = exp(A j δ)`` (compiled, :mod:`.expm`) for the J + 1
  points j = 0…J of a step h = J δ: ``Φ_J`` marches from step to step, and the others give
  exact values inside a step, so a sign change is narrowed to one *cell* of length δ by
  bisection;
* inside a cell, the Taylor series ``z(s) = Σ_k (A^k w) s^k / k!`` from the cell's start
  state w, summed to round-off.  Each coordinate is then a short polynomial, so a crossing
  or a turning point is a polynomial root, found by safeguarded Newton iteration.

The step is chosen so that ρh = ``step_angle`` with ρ the largest |eigenvalue| of A: each
mode turns by at most that angle per step.  Unlike the complex modal form this needs no
well-conditioned eigenvector matrix, so critically damped or defective systems (repeated
eigenvalues from identical clocks on a fixed support, say) need no separate path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..system.assemble import AssembledSystem, state_matrix

STEP_ANGLE = 0.7
"""Default ρh, rad: a step is 1/9 of the fastest mode's period."""

MAX_STEP_ANGLE = 1.5
"""Largest ρh, rad, allowed: beyond it a turning point may hide inside a step."""

CELLS = 64
"""Cells per step: ρδ = 0.011 rad, where a Taylor series of degree 7 is exact (fastest in
benchmarks: 32 cells need degree 8-9, 128 cells a longer bisection and more cache)."""

TAYLOR_TOLERANCE = 1e-17
"""The Taylor series is cut where ‖(A δ)^k‖/k! (in scaled units) drops below this: a tenth
of round-off."""


@dataclass(frozen=True)
class Flow:
    """Everything the compiled loop needs about one system (SI units).

    Attributes
    ----------
    matrix : ndarray, shape (2n, 2n)
        A, 1/s.
    cell : float
        δ, s; a step is h = J δ.
    cell_maps : ndarray, shape (J + 1, 2n, 2n)
        Φ_j = exp(A j δ), j = 0…J.
    taylor_order : int
        Degree of the Taylor series used inside a cell.
    jumps : ndarray, shape (N, n)
        Row i: the velocity change M⁻¹ q_i of escapement i for a positive crossing (Eq. 5), m/s.
    pendulum_index : ndarray of int, shape (N,)
        Position of each pendulum coordinate in q.
    """

    matrix: np.ndarray
    cell: float
    cell_maps: np.ndarray
    taylor_order: int
    jumps: np.ndarray
    pendulum_index: np.ndarray

    @property
    def step(self) -> float:
        """h, s."""
        return self.cell * (len(self.cell_maps) - 1)


def make_flow(assembled: AssembledSystem, *, step_angle: float = STEP_ANGLE, cells: int = CELLS) -> Flow:
    """Precompute the cell maps, the Taylor order and the escapement jumps of ``assembled``."""
    if not 0.0 < step_angle <= MAX_STEP_ANGLE:
        raise ValueError(f"step_angle must be in (0, {MAX_STEP_ANGLE}] rad, got {step_angle!r}")
    matrix = state_matrix(assembled)
    rho = np.abs(assembled.state_eigen[0]).max()
    cell = step_angle / rho / cells
    scale, scaled = _well_scaled(matrix, rho)
    return Flow(matrix=matrix, cell=cell, cell_maps=_cell_maps(scaled, scale, cell, cells),
                taylor_order=_taylor_order(scaled, cell),
                jumps=np.linalg.solve(assembled.mass, assembled.impulses.T).T.copy(),
                pendulum_index=np.array(assembled.pendulum_index, dtype=np.int64))


def _well_scaled(matrix: np.ndarray, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """The scale S = diag(1, 1/ρ) and S A S⁻¹: A in units where q̇ ~ ρ q, so well scaled."""
    n = matrix.shape[0] // 2
    scale = np.concatenate([np.ones(n), np.full(n, 1.0 / rho)])
    return scale, matrix * scale[:, None] / scale[None, :]


def _cell_maps(scaled: np.ndarray, scale: np.ndarray, cell: float, cells: int) -> np.ndarray:
    """exp(A j δ), j = 0…J, from the well-scaled matrix S A S⁻¹ (exp(A t) = S⁻¹ exp(S A S⁻¹ t) S)."""
    from .expm import cell_maps   # numba loads here, not when the package is imported

    return cell_maps(scaled, cell, cells) / scale[None, :, None] * scale[None, None, :]


def _taylor_order(scaled: np.ndarray, cell: float) -> int:
    """Smallest degree whose next terms are below TAYLOR_TOLERANCE, for S A S⁻¹ δ."""
    from .expm import taylor_degree

    order = taylor_degree(scaled, cell, TAYLOR_TOLERANCE)
    if order < 0:
        raise RuntimeError("the Taylor series of exp(A δ) does not converge; the system is too stiff")
    return order

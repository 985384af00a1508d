"""The exact flow between firings: ż = A z, z = (q, q̇), solved by the matrix exponential.

Between escapement firings the clock system is linear (Eq. 4 without the impulses), so its
motion over a time s is ``z(s) = exp(A s) z(0)`` exactly.  The simulator uses the exponential
in two forms, both exact to round-off:

* a fixed step ``Φ = exp(A h)`` (scipy's Padé scaling-and-squaring, computed once) to march
  from one step end to the next and look for sign changes;
* inside a step, the Taylor series ``z(s) = Σ_k (A^k z) s^k / k!`` summed to round-off.  It
  turns each coordinate into a polynomial in s, so a crossing or a turning point is the root
  of a polynomial, found by safeguarded Newton iteration to round-off.

The step h is chosen so that ρh = ``step_angle`` with ρ the largest |eigenvalue| of A: each
mode turns by at most that angle per step.  Unlike the complex modal form this needs no
well-conditioned eigenvector matrix, so critically damped or defective systems (repeated
eigenvalues from identical clocks on a fixed support, say) need no separate path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..system.assemble import AssembledSystem, state_matrix

STEP_ANGLE = 0.35
"""Default ρh, rad (a step is 1/18 of the fastest mode's period): the fastest in benchmarks,
where short steps (cheap) and short Taylor series (cheap crossings) balance."""

TAYLOR_TOLERANCE = 1e-18
"""The Taylor series is cut where ‖(A h)^k‖/k! (in scaled units) drops below this."""


@dataclass(frozen=True)
class Flow:
    """Everything the compiled loop needs about one system (SI units).

    Attributes
    ----------
    matrix : ndarray, shape (2n, 2n)
        A, 1/s.
    step : float
        h, s.
    step_map : ndarray, shape (2n, 2n)
        Φ = exp(A h).
    taylor_order : int
        Number of Taylor terms beyond the constant one used inside a step.
    jumps : ndarray, shape (N, n)
        Row i: the velocity change M⁻¹ q_i of escapement i for a positive crossing (Eq. 5), m/s.
    pendulum_index : ndarray of int, shape (N,)
        Position of each pendulum coordinate in q.
    """

    matrix: np.ndarray
    step: float
    step_map: np.ndarray
    taylor_order: int
    jumps: np.ndarray
    pendulum_index: np.ndarray

    @property
    def inverse_factorials(self) -> np.ndarray:
        return np.array([1.0 / math.factorial(k) for k in range(self.taylor_order + 1)])


def make_flow(assembled: AssembledSystem, *, step_angle: float = STEP_ANGLE) -> Flow:
    """Precompute the step map, the Taylor order and the escapement jumps of ``assembled``."""
    if not 0.0 < step_angle <= 1.0:
        raise ValueError(f"step_angle must be in (0, 1] rad, got {step_angle!r}")
    matrix = state_matrix(assembled)
    rho = np.abs(np.linalg.eigvals(matrix)).max()
    step = step_angle / rho
    return Flow(matrix=matrix, step=step, step_map=scipy.linalg.expm(matrix * step),
                taylor_order=_taylor_order(matrix, step, rho),
                jumps=np.linalg.solve(assembled.mass, assembled.impulses.T).T.copy(),
                pendulum_index=np.array(assembled.pendulum_index, dtype=np.int64))


def _taylor_order(matrix: np.ndarray, step: float, rho: float) -> int:
    """Smallest order whose next terms are below TAYLOR_TOLERANCE, in units where q̇ ~ ρ q."""
    n = matrix.shape[0] // 2
    scale = np.concatenate([np.ones(n), np.full(n, 1.0 / rho)])
    scaled = (matrix * scale[:, None] / scale[None, :]) * step
    term = np.eye(2 * n)
    for order in range(1, 60):
        term = scaled @ term / order
        if order >= 8 and np.linalg.norm(term, 2) < TAYLOR_TOLERANCE:
            return order
    raise RuntimeError("the Taylor series of exp(A h) does not converge; the system is too stiff")

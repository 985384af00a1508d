"""The related damped linear system: modal, coupling and damped decay rates (Sec. 4.5).

In unit-normalised normal coordinates the damping matrix is ``C_w = Xᵀ C_x X`` (Eq. 13);
its entries are ω_decay(i,j)/ω_decay pend, the diagonal being the modal decay rates of the
uncoupled approximation.  The exact damped modes are the complex eigenvalues
``−ω_decay[k] ± i ω_nd[k]`` of the first-order system; each is matched to the undamped
mode its displacement shape overlaps most (an assignment, so no mode is used twice).

On a free support no force depends on the displacement y, so y is left out of the state
z = (q, q̇): its λ = 0 (a double, defective one on a frictionless board) never reaches the
eigen-solver, and the shapes are the eigenvectors' velocity parts.  What remains of the
rigid-body mode is its velocity, which decays at the reported rate (0 on a frictionless
board, where momentum is kept).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..system.assemble import AssembledSystem
from .modes import UndampedModes, free_coordinates


@dataclass(frozen=True)
class DampedModes:
    """Decay rates and damped frequencies, matched to the undamped modes.

    Attributes
    ----------
    coupling : ndarray, shape (n, n)
        C_w = Xᵀ C_x X = ω_decay(i,j) / ω_decay pend.
    decay_ratios : ndarray, shape (n,)
        ω_decay[k] / ω_decay pend = −Re λ_k / ω_decay pend; for a rigid-body mode the decay
        rate of its velocity (its displacement does not decay).
    frequency_ratios : ndarray, shape (n,)
        ω_nd[k] / ω_n pend = Im λ_k / ω_n pend; 0 for an overdamped or a rigid-body mode.
    overdamped : tuple of bool
        Whether the matched eigenvalue of a mode that is not rigid-body is real.  An
        overdamped mode reports its slower real eigenvalue as its decay rate.
    """

    coupling: np.ndarray
    decay_ratios: np.ndarray
    frequency_ratios: np.ndarray
    overdamped: tuple[bool, ...]


def damped_modes(assembled: AssembledSystem, modes: UndampedModes) -> DampedModes:
    """Form C_w and match the damped eigenvalues to the undamped modes."""
    damping = assembled.dimensionless()[1]
    coupling = modes.vectors.T @ damping @ modes.vectors
    p = assembled.reference
    omega_n = p.natural_frequency(assembled.gravity)

    eigenvalues, shapes = _state_eigen(assembled)
    scale = np.abs(eigenvalues).max()
    keep = eigenvalues.imag >= -1e-12 * scale          # one of each complex pair, all real ones
    eigenvalues, shapes = eigenvalues[keep], shapes[:, keep]
    mass = assembled.dimensionless()[0]
    norms = np.sqrt(np.sum(shapes.conj() * (mass @ shapes), axis=0).real)
    overlap = np.abs(modes.vectors.T @ mass @ shapes) / norms   # (mode, eigenvalue) in [0, 1]
    real = np.abs(eigenvalues.imag) <= 1e-12 * scale
    rows, cols = scipy.optimize.linear_sum_assignment(-overlap)
    chosen = cols[np.argsort(rows)]
    best_mode = overlap.argmax(axis=0)
    for k, j in enumerate(chosen):
        if real[j]:  # overdamped: two real eigenvalues share the shape; report the slower
            candidates = np.flatnonzero(real & (best_mode == k))
            if len(candidates):
                chosen[k] = candidates[np.argmax(eigenvalues.real[candidates])]
    matched = eigenvalues[chosen]
    return DampedModes(
        coupling=coupling,
        decay_ratios=-matched.real / p.decay_rate,
        frequency_ratios=np.abs(matched.imag) / omega_n,
        overdamped=tuple(bool(r and not rigid) for r, rigid in zip(real[chosen], modes.rigid_body)),
    )


def _state_eigen(assembled: AssembledSystem) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (1/s) of ż = A z and each eigenvector's shape over the coordinates."""
    n = assembled.size
    free = free_coordinates(assembled)
    if not len(free):
        values, vectors = assembled.state_eigen
        return values, vectors[:n]
    kept = np.setdiff1d(np.arange(2 * n), free)      # every velocity, the held displacements
    values, vectors = np.linalg.eig(assembled.state_matrix[np.ix_(kept, kept)])
    return values, vectors[-n:]

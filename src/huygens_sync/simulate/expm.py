"""exp(A t) for small matrices, compiled: scaling and squaring around a Taylor series.

Used for the cell maps of :mod:`.flow`.  It calls no BLAS, so no idle BLAS threads have to
wake (on a small machine they made each 6×6 scipy expm take milliseconds).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def exp_matrices(matrix, times):
    """exp(A t) for each t: scaling and squaring around a Taylor series (no BLAS, so no idle
    BLAS threads to wake).  Meant for small, well-scaled matrices (see :mod:`.flow`)."""
    size = matrix.shape[0]
    out = np.empty((times.shape[0], size, size))
    scaled = np.empty((size, size))
    term = np.empty((size, size))
    product = np.empty((size, size))
    for m in range(times.shape[0]):
        norm = 0.0
        for i in range(size):
            row = 0.0
            for j in range(size):
                row += abs(matrix[i, j] * times[m])
            norm = max(norm, row)
        squarings = 0
        while norm > 0.5:
            norm *= 0.5
            squarings += 1
        factor = times[m] / 2.0**squarings
        result = out[m]
        for i in range(size):
            for j in range(size):
                scaled[i, j] = matrix[i, j] * factor
                term[i, j] = 1.0 if i == j else 0.0
                result[i, j] = term[i, j]
        for k in range(1, 21):                      # ‖·‖ ≤ 0.5: 0.5²¹/21! < 1e-22
            for i in range(size):
                for j in range(size):
                    acc = 0.0
                    for l in range(size):
                        acc += term[i, l] * scaled[l, j]
                    product[i, j] = acc / k
            for i in range(size):
                for j in range(size):
                    term[i, j] = product[i, j]
                    result[i, j] += term[i, j]
        for _ in range(squarings):
            for i in range(size):
                for j in range(size):
                    acc = 0.0
                    for l in range(size):
                        acc += result[i, l] * result[l, j]
                    product[i, j] = acc
            for i in range(size):
                for j in range(size):
                    result[i, j] = product[i, j]
    return out

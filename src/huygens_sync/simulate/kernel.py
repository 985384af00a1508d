"""The compiled event loop: march, detect, refine, fire — many firings per call.

One call of :func:`advance` runs a system from time ``t`` to ``t_stop`` (or until a record
buffer is full) and updates the state in place.  Each pass of the loop:

1. takes a step ``z ← Φ z`` (a shorter one by Taylor series at the end of the run);
2. looks at every pendulum i with its *side* ``side[i]`` = ±1 (which side of zero it is on):
   * a sign change of x_i against its side is a crossing inside the step;
   * a turning point inside the step (ẋ_i changes sign) that comes close to zero is examined
     exactly, since the pendulum may have crossed and come back (two crossings in one step);
     turning points are also where amplitudes are recorded, from ``peak_from`` on;
3. refines each crossing time to round-off on the step's Taylor polynomial; the earliest
   crossing and every other one within ``window`` seconds of it fire *together* at that
   instant, each with the direction it crosses in, so exactly simultaneous firings give the
   summed impulse of Eq. (15);
4. moves to the firing instant, applies ``ẋ += d·M⁻¹q_i`` for each firing escapement
   (Eq. 5; not below its ``min_speed``, Sec. 7.2), sets the fired pendulums exactly to zero
   and flips their sides.  Setting x_i = 0 (not its round-off image) is what keeps a pendulum
   from firing twice at one crossing.

Edge cases, by design:

* a pendulum that starts exactly at zero is taken as just past a crossing in the direction
  of its velocity (no firing at t = 0); one at rest exactly at zero gets its side when it
  first moves;
* a pendulum found on the wrong side at the start of a step (it crossed within ``window`` of
  another firing) fires at once;
* a crossing with speed ≈ 0 still fires if x changes sign; a touch of zero that does not
  change the sign is not a crossing;
* a pendulum that never reaches zero again simply never fires; the run goes on to ``t_stop``.

Limitation: a grazing swing whose velocity also changes sign twice inside one step (both x
and ẋ ≈ 0 within ρh ≤ 1 rad) is not resolved.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_FAST = {"reassoc", "contract", "nsz", "arcp"}
"""Floating-point licences that allow vectorised sums; infinities and NaNs keep their meaning."""

REACHED_STOP = 0
BUFFER_FULL = 1


@njit(cache=True, nogil=True, inline="always")
def _polynomial(coefficients, s):
    """Value and derivative of Σ c_k s^k (Horner)."""
    value = 0.0
    slope = 0.0
    for k in range(coefficients.shape[0] - 1, -1, -1):
        slope = slope * s + value
        value = value * s + coefficients[k]
    return value, slope


@njit(cache=True, nogil=True, inline="always")
def _root(coefficients, lo, hi):
    """A root of the polynomial in [lo, hi], where it changes sign, to round-off.

    Newton's method, kept inside the bracket by bisection.
    """
    f_lo, slope_lo = _polynomial(coefficients, lo)
    f_hi, slope_hi = _polynomial(coefficients, hi)
    if f_lo == 0.0:
        return lo
    if f_hi == 0.0:
        return hi
    tolerance = 4.0 * 2.220446049250313e-16 * max(abs(lo), abs(hi))   # a few ulps of the step
    # First guess: the root of the cubic Hermite interpolant (two Newton steps from the secant).
    width = hi - lo
    a, b = slope_lo * width, slope_hi * width
    c = 3.0 * (f_hi - f_lo) - 2.0 * a - b
    d = 2.0 * (f_lo - f_hi) + a + b
    tau = f_lo / (f_lo - f_hi)
    for _ in range(2):
        slope = a + tau * (2.0 * c + 3.0 * d * tau)
        if slope != 0.0:
            tau = min(max(tau - (f_lo + tau * (a + tau * (c + tau * d))) / slope, 0.0), 1.0)
    s = lo + tau * width
    for _ in range(100):
        f, slope = _polynomial(coefficients, s)
        if f == 0.0:
            return s
        if (f < 0.0) == (f_lo < 0.0):
            lo = s
        else:
            hi = s
        new = s - f / slope if slope != 0.0 else 0.5 * (lo + hi)
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        if abs(new - s) <= tolerance or hi - lo <= tolerance:
            return new
        s = new
    return s


@njit(cache=True, nogil=True, inline="always")
def _build_series(matrix, z, series, inverse_factorials):
    """series[k] = A^k z / k!: the Taylor coefficients of z(s).

    A = [[0, I], [·, ·]]: the upper half of A·w is the lower half of w, so only the lower
    rows of A are multiplied out.
    """
    size = z.shape[0]
    n = size // 2
    for j in range(size):
        series[0, j] = z[j]
    for k in range(1, series.shape[0]):
        scale = 1.0 / k
        for i in range(n):
            series[k, i] = series[k - 1, n + i] * scale
        for i in range(n, size):
            acc = 0.0
            for j in range(size):
                acc += matrix[i, j] * series[k - 1, j]
            series[k, i] = acc * scale


@njit(cache=True, nogil=True, inline="always")
def _evaluate_series(series, s, out):
    for j in range(out.shape[0]):
        value = 0.0
        for k in range(series.shape[0] - 1, -1, -1):
            value = value * s + series[k, j]
        out[j] = value


@njit(cache=True, nogil=True, inline="always")
def _may_graze(xa, xb, va, vb, length, step):
    """Whether x (positive at both ends, with ẋ changing sign inside) may dip to zero.

    The cubic Hermite interpolant through both ends is within (ρL)⁴/384 ≈ 2·10⁻⁴ of the
    swing's size of x; its turning value is trusted when it clears zero by a hundred times that.
    """
    a = va * length                   # the cubic p(τ) = x_a + a τ + c τ² + d τ³, τ ∈ [0, 1]
    bb = vb * length
    c = 3.0 * (xb - xa) - 2.0 * a - bb
    d = 2.0 * (xa - xb) + a + bb
    # p'(τ) = a + 2c τ + 3d τ² changes sign once in [0, 1] (a·b ≤ 0): the root with p'' > 0.
    lowest = min(xa, xb)
    if d == 0.0:
        if c != 0.0:
            tau = -a / (2.0 * c)
            if 0.0 <= tau <= 1.0:
                lowest = min(lowest, xa + tau * (a + tau * c))
    else:
        disc = c * c - 3.0 * a * d
        if disc >= 0.0:
            for sign in (-1.0, 1.0):
                tau = (-c + sign * np.sqrt(disc)) / (3.0 * d)
                if 0.0 <= tau <= 1.0:
                    lowest = min(lowest, xa + tau * (a + tau * (c + tau * d)))
    size = abs(xa) + abs(xb) + (abs(va) + abs(vb)) * step
    return lowest <= 0.02 * size


@njit(cache=True, nogil=True)
def advance(matrix, step_map, step, inverse_factorials, jumps, pendulum_index, min_speed,
            window, peak_from, sample_times, z, side, clock, t_stop, counters,
            c_time, c_clock, c_direction, c_before, c_after, c_fired,
            p_time, p_clock, p_value, s_state):
    """Run from ``clock[0]`` to ``t_stop``; returns the status.

    ``z`` (state), ``side`` and ``clock`` are updated in place; ``clock`` = (t, carry) is the
    time as a compensated (Kahan) sum, so that 10⁶ swings of small steps do not drift by
    the round-off of each addition.  ``counters`` holds the number of
    crossings, peaks and samples written so far and the index of the next sample time;
    records go to the ``c_*``, ``p_*`` and ``s_state`` buffers.  ``status`` is
    :data:`BUFFER_FULL` if the call stopped early to let the caller empty a buffer.
    """
    size = z.shape[0]
    n = size // 2
    clocks = pendulum_index.shape[0]
    order = inverse_factorials.shape[0]
    series = np.empty((order, size))
    z_new = np.empty(size)
    x_poly = np.empty(order)
    v_poly = np.empty(order)
    crossing_at = np.empty(clocks)
    peak_at = np.empty(clocks)
    peak_value = np.empty(clocks)
    before = np.empty(clocks)
    t = clock[0]
    carry = clock[1]

    while t < t_stop:
        length = min(step, t_stop - t)
        due = counters[3]
        while due < sample_times.shape[0] and sample_times[due] <= t + length:
            due += 1
        if (counters[0] + clocks > c_time.shape[0] or counters[1] + clocks > p_time.shape[0]
                or counters[2] + due - counters[3] > s_state.shape[0]):
            clock[0] = t
            clock[1] = carry
            return BUFFER_FULL
        built = False
        if length == step:
            for i in range(size):
                acc = 0.0
                for j in range(size):
                    acc += step_map[i, j] * z[j]
                z_new[i] = acc
        else:
            _build_series(matrix, z, series, inverse_factorials)
            built = True
            _evaluate_series(series, length, z_new)

        first = np.inf
        for i in range(clocks):
            crossing_at[i] = np.inf
            peak_at[i] = np.inf
            p = pendulum_index[i]
            xa, xb, va, vb = z[p], z_new[p], z[n + p], z_new[n + p]
            if side[i] == 0:
                continue
            if side[i] * xa < 0.0:          # already past zero: fire now
                crossing_at[i] = 0.0
                first = 0.0
                continue
            crossed = side[i] * xb < 0.0
            turning = va * vb <= 0.0 and not (va == 0.0 and vb == 0.0)
            if turning and not crossed and t < peak_from:
                turning = _may_graze(side[i] * xa, side[i] * xb, side[i] * va, side[i] * vb, length, step)
            if not (crossed or turning):
                continue
            if not built:
                _build_series(matrix, z, series, inverse_factorials)
                built = True
            for k in range(order):
                x_poly[k] = series[k, p]
                v_poly[k] = series[k, n + p]
            lo, hi = 0.0, length
            if turning:
                s_peak = _root(v_poly, 0.0, length)
                x_peak, _ = _polynomial(x_poly, s_peak)
                if side[i] * x_peak < 0.0:
                    hi = s_peak             # it crosses before turning back
                    crossed = True
                else:
                    peak_at[i] = s_peak
                    peak_value[i] = x_peak
                    lo = s_peak             # if it crosses, it does so after the turn
            if crossed:
                crossing_at[i] = _root(x_poly, lo, hi)
                first = min(first, crossing_at[i])

        if first == np.inf:                  # no crossing: accept the step
            # (calls guarded here: passing arrays to a call costs more than the step itself)
            if t >= peak_from:
                _record_peaks(peak_at, peak_value, length, t, counters, p_time, p_clock, p_value)
            if due > counters[3]:
                _record_samples(series, built, matrix, z, inverse_factorials, t, length, sample_times,
                                counters, s_state)
            for j in range(size):
                z[j] = z_new[j]
            for i in range(clocks):
                if side[i] == 0 and z[pendulum_index[i]] != 0.0:
                    side[i] = 1 if z[pendulum_index[i]] > 0.0 else -1
            t, carry = _add_time(t, carry, length)
            continue

        if first > 0.0:
            if not built:
                _build_series(matrix, z, series, inverse_factorials)
                built = True
            if t >= peak_from:
                _record_peaks(peak_at, peak_value, first, t, counters, p_time, p_clock, p_value)
            if due > counters[3]:
                _record_samples(series, built, matrix, z, inverse_factorials, t, first, sample_times,
                                counters, s_state)
            _evaluate_series(series, first, z)
            t, carry = _add_time(t, carry, first)
        for i in range(clocks):
            before[i] = z[n + pendulum_index[i]]
        for i in range(clocks):
            if crossing_at[i] - first > window:
                continue
            p = pendulum_index[i]
            direction = -side[i]
            fired = abs(before[i]) >= min_speed[i]
            if fired:
                for j in range(n):
                    z[n + j] += direction * jumps[i, j]
            z[p] = 0.0
            side[i] = direction
            k = counters[0]
            c_time[k] = t
            c_clock[k] = i
            c_direction[k] = direction
            c_before[k] = abs(before[i])
            c_fired[k] = fired
            counters[0] = k + 1
        for k in range(counters[0] - 1, -1, -1):   # speeds after the whole simultaneous set
            if c_time[k] != t:
                break
            c_after[k] = abs(z[n + pendulum_index[c_clock[k]]])
    clock[0] = t
    clock[1] = carry
    return REACHED_STOP


@njit(cache=True, nogil=True, inline="always")
def _add_time(t, carry, dt):
    """Kahan summation: t + dt, with the lost low-order part kept in ``carry``."""
    y = dt - carry
    total = t + y
    return total, (total - t) - y


@njit(cache=True, nogil=True)
def _record_peaks(peak_at, peak_value, until, t, counters, p_time, p_clock, p_value):
    for i in range(peak_at.shape[0]):
        if peak_at[i] < until:
            k = counters[1]
            p_time[k] = t + peak_at[i]
            p_clock[k] = i
            p_value[k] = peak_value[i]
            counters[1] = k + 1


@njit(cache=True, nogil=True)
def _record_samples(series, built, matrix, z, inverse_factorials, t, until, sample_times,
                    counters, s_state):
    """Write the state at every sample time in (t, t + until]."""
    while counters[3] < sample_times.shape[0] and sample_times[counters[3]] <= t + until:
        if not built:
            _build_series(matrix, z, series, inverse_factorials)
            built = True
        _evaluate_series(series, max(sample_times[counters[3]] - t, 0.0), s_state[counters[2]])
        counters[2] += 1
        counters[3] += 1

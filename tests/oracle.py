"""An independent reference integrator of the impulsive clock model (test oracle).

It shares nothing with the package's simulator but the assembled matrices: between firings
``M q̈ + C q̇ + K q = 0`` is integrated as ``ż = A z``, ``z = (q, q̇)``, by
``scipy.integrate.solve_ivp`` (DOP853), restarted at every zero crossing of a pendulum
coordinate ``x_i = q[pendulum_index[i]]``.  At a crossing in direction ``d = sign(ẋ_i⁻)``
escapement i fires: ``q̇ += M⁻¹ impulses[i] · d`` (Eq. 5 of Senator 2006), unless the optional
``min_speed[i]`` exceeds ``|ẋ_i⁻|`` (the crossing is still recorded, ``fired=False``).

solve_ivp's traps, and how they are avoided here:

(a) A restart at a root re-detects the same root.  Each pendulum has a *side* (+1, −1, or 0
    for undetermined); its event function is ``side_i · x_i`` with ``direction = −1``, so only
    a passage from its current side to the other counts.  Just after a crossing the side is
    flipped, and whether the restart point sits a round-off before or after the root the
    event function then either stays positive or rises through zero, which a ``direction =
    −1`` event ignores.
(b) Two crossings inside one step go unseen (the event function has the same sign at both
    ends).  ``max_step`` is 1/40 of the shortest modal period 2π/|λ| of A
    (``max_step_fraction``): at 1/20 the fixed-pivot speeds drift by ~1e-9 relative over 200
    crossings at rtol = atol = 1e-12, at 1/40 by ~5e-12.  A pendulum found on the far side of
    its zero and moving away at a restart (a lost crossing) raises RuntimeError.
(c) Terminal events: solve_ivp reports only the earliest root of the step.  After each stop
    every other pendulum is tested for a crossing within ``window`` s of that root (sign of
    its event function at ``t_e ± window`` on the step's dense output); all of them fire
    together at ``t_e``: their impulses are summed, each direction taken from its velocity
    before the firing.

Roots come from solve_ivp's brentq on the dense output (xtol = 4 eps, i.e. round-off) and
are polished by a Newton step on the same interpolant.  The initial side of a pendulum is
``sign(x)`` if ``x != 0``, else ``sign(ẋ)`` (a pendulum starting at exactly zero is taken as
just past its crossing: no firing at t = 0), else the sign of the first non-zero time
derivative ``(Aᵏ z)_x``; if all vanish the pendulum stays undetermined (it cannot move
before the next firing) and is looked at again after every firing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = ["OracleRun", "integrate", "first_order_matrix", "kick", "shortest_period"]


@dataclass(frozen=True)
class OracleRun:
    """The crossings of one oracle run, in time order.

    Attributes
    ----------
    times : ndarray
        Crossing times, s, sorted (simultaneous crossings: each its own root).
    clocks : ndarray of int
        0-based clock index of each crossing.
    fired : ndarray of bool
        Whether the escapement fired (False only when ``|ẋ⁻| < min_speed``).
    velocity_before : ndarray
        ẋ_i just before the crossing (signed), m/s.
    final_state : ndarray, shape (2n,)
        z = (q, q̇) at ``t_end``.
    """

    times: np.ndarray
    clocks: np.ndarray
    fired: np.ndarray
    velocity_before: np.ndarray
    final_state: np.ndarray


def first_order_matrix(assembled) -> np.ndarray:
    """A of ż = A z between firings, built here from M, C, K (not the package's)."""
    m = np.asarray(assembled.mass, dtype=float)
    n = m.shape[0]
    m_inv_k = np.linalg.solve(m, np.asarray(assembled.stiffness, dtype=float))
    m_inv_c = np.linalg.solve(m, np.asarray(assembled.damping, dtype=float))
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -m_inv_k
    a[n:, n:] = -m_inv_c
    return a


def shortest_period(assembled) -> float:
    """min 2π/|λ| over the eigenvalues λ ≠ 0 of A, s."""
    lam = np.abs(np.linalg.eigvals(first_order_matrix(assembled)))
    lam = lam[lam > 0]
    return float(2 * np.pi / lam.max()) if lam.size else np.inf


def kick(assembled, qdot, clocks, directions) -> np.ndarray:
    """q̇ + M⁻¹ Σ impulses[i] · d_i for the escapements ``clocks`` firing in ``directions``."""
    total = np.zeros(len(qdot))
    for i, d in zip(clocks, directions):
        total += np.asarray(assembled.impulses[i], dtype=float) * d
    return np.asarray(qdot, dtype=float) + np.linalg.solve(np.asarray(assembled.mass, dtype=float), total)


def _initial_side(a: np.ndarray, z: np.ndarray, p: int) -> int:
    """Side of coordinate p: sign of the first non-zero of x, ẋ, ẍ, … (0 if none)."""
    deriv = np.array(z, dtype=float)
    for _ in range(len(z) + 1):  # Cayley-Hamilton: if these all vanish, x ≡ 0
        if deriv[p] != 0.0:
            return 1 if deriv[p] > 0 else -1
        deriv = a @ deriv
    return 0


def integrate(assembled, z0, t_end, *, min_speed=None, rtol=1e-12, atol=1e-12,
              window=1e-12, max_step_fraction=1 / 40, max_step=None, method="DOP853") -> OracleRun:
    """Integrate the impulsive clock model from z0 (SI) at t = 0 to ``t_end``.

    Parameters
    ----------
    assembled : AssembledSystem
        Uses ``mass``, ``damping``, ``stiffness``, ``impulses``, ``pendulum_index`` only.
    z0 : array_like, shape (2n,)
        (q0, q̇0).
    t_end : float
        s, > 0.
    min_speed : array_like, shape (N,), optional
        Escapement i fires only if ``|ẋ_i⁻| >= min_speed[i]``.
    rtol, atol : float
        solve_ivp tolerances.
    window : float
        s; crossings within this of the earliest one are fired together (never less than
        16 eps · t, the round-off of the roots, so that long runs keep the guarantee).
    max_step_fraction : float
        max_step as a fraction of :func:`shortest_period`.
    max_step : float, optional
        s, instead: for stiff systems, whose shortest period is that of a fast decaying mode
        (a fraction of the shortest period of the modes that can make a pendulum cross).
    method : str
        solve_ivp's method; "Radau" (implicit, given the Jacobian A) for stiff systems.
    """
    a = first_order_matrix(assembled)
    n = a.shape[0] // 2
    pidx = tuple(int(p) for p in assembled.pendulum_index)
    n_clocks = len(pidx)
    z = np.array(z0, dtype=float).reshape(-1)
    if z.shape != (2 * n,):
        raise ValueError(f"z0 must have {2 * n} entries, got {z.shape}")
    if min_speed is None:
        min_speed = np.zeros(n_clocks)
    min_speed = np.broadcast_to(np.asarray(min_speed, dtype=float), (n_clocks,))
    if max_step is None:
        max_step = max_step_fraction * shortest_period(assembled)
    if not np.isfinite(max_step):
        max_step = np.inf
    implicit = {} if method == "DOP853" else {"jac": a}

    def rhs(t, y):
        return a @ y

    sides = [0] * n_clocks
    for i, p in enumerate(pidx):
        sides[i] = _initial_side(a, z, p)

    times, clocks, fired, v_before = [], [], [], []
    t0 = 0.0
    stalled = 0
    t_end = float(t_end)
    while t0 < t_end:
        for i, p in enumerate(pidx):      # an undetermined pendulum may have been set moving
            if sides[i] == 0:
                sides[i] = _initial_side(a, z, p)
        active = [i for i in range(n_clocks) if sides[i] != 0]
        for i in active:                  # on the far side and moving away: a lost crossing
            p = pidx[i]
            if sides[i] * z[p] < 0.0 and sides[i] * z[n + p] < 0.0:
                raise RuntimeError(f"clock {i} crossed unseen before t = {t0} (lower max_step_fraction "
                                   f"or widen the window)")

        def make_event(p, s):
            def event(t, y):
                return s * y[p]
            event.terminal = True
            event.direction = -1
            return event

        events = [make_event(pidx[i], sides[i]) for i in active]
        sol = solve_ivp(rhs, (t0, t_end), z, method=method, rtol=rtol, atol=atol,
                        max_step=max_step, events=events or None, dense_output=True, **implicit)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed at t = {sol.t[-1]}: {sol.message}")
        if sol.status == 0:               # reached t_end without a crossing
            z = sol.y[:, -1].copy()
            t0 = t_end
            break

        dense = sol.sol
        group = [(_newton(dense, pidx[i], float(sol.t_events[k][0])), i)
                 for k, i in enumerate(active) if len(sol.t_events[k])]
        t_first = min(root for root, _ in group)
        w = max(window, 16 * np.finfo(float).eps * max(1.0, abs(t_first)))  # ≥ root round-off
        lo, hi = t_first - w, t_first + w
        reported = {i for _, i in group}
        for i in active:
            p, s = pidx[i], sides[i]
            if i in reported:
                continue
            if s * dense(hi)[p] <= 0.0 and s * dense(lo)[p] > 0.0:
                root = brentq(lambda t: s * dense(t)[p], lo, hi, xtol=1e-300,
                              rtol=4 * np.finfo(float).eps)
                group.append((_newton(dense, p, root), i))
        group.sort()

        z = dense(t_first).copy()
        fire_clocks, fire_dirs = [], []
        for root, i in group:
            p = pidx[i]
            v = float(dense(root)[n + p])
            d = (1 if v > 0 else -1) if v != 0.0 else -sides[i]
            do_fire = abs(v) >= min_speed[i]
            times.append(root)
            clocks.append(i)
            fired.append(do_fire)
            v_before.append(v)
            sides[i] = d
            if do_fire:
                fire_clocks.append(i)
                fire_dirs.append(d)
        if fire_clocks:
            z[n:] = kick(assembled, z[n:], fire_clocks, fire_dirs)
        if t_first <= t0:
            stalled += 1
            if stalled > 2 * n_clocks + 2:
                raise RuntimeError(f"no progress past t = {t0}: the same root keeps recurring")
        else:
            stalled = 0
        t0 = max(t0, t_first)

    order = np.argsort(np.asarray(times), kind="stable")
    return OracleRun(
        times=np.asarray(times, dtype=float)[order],
        clocks=np.asarray(clocks, dtype=int)[order],
        fired=np.asarray(fired, dtype=bool)[order],
        velocity_before=np.asarray(v_before, dtype=float)[order],
        final_state=z,
    )


def _newton(dense, p: int, t: float, steps: int = 2) -> float:
    """Polish a root of x_p(t) on the dense output (kept only if it moves < 1 ns)."""
    n = dense(t).shape[0] // 2
    t_new = t
    for _ in range(steps):
        y = dense(t_new)
        if y[n + p] == 0.0 or y[p] == 0.0:
            break
        step = y[p] / y[n + p]
        if not abs(step) < 1e-9:
            return t
        t_new -= step
    return t_new

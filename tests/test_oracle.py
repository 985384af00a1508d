"""The reference integrator of ``tests/oracle.py`` against closed-form truth.

Nothing here uses the package's simulator: the checks are the fixed-pivot clock solved in
closed form (Sec. 3: zero crossings every π/ω_d, the return map of Eq. 6), the matrix
exponential of the free motion, the symmetry of an exactly anti-phase pair, and momentum
conservation of the escapement impulses on a sliding support.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import expm

import huygens_sync as hs
from huygens_sync.system.reference import reference_clock

from oracle import OracleRun, integrate, kick

MOVING_SUPPORT = ("sliding-pivot", "table1-identical", "table1-sluggish", "table2-identical",
                  "table2-sluggish", "table3-identical", "table3-sluggish")


def state_matrix(assembled) -> np.ndarray:
    """A of ż = A z, written out again here (M⁻¹ by inversion)."""
    n = assembled.size
    m_inv = np.linalg.inv(assembled.mass)
    return np.vstack([np.hstack([np.zeros((n, n)), np.eye(n)]),
                      np.hstack([-m_inv @ assembled.stiffness, -m_inv @ assembled.damping])])


def fixed_pivot():
    system = hs.preset("fixed-pivot")
    return hs.assemble(system), reference_clock(system.reference_pendulum, system.gravity)


def limit_cycle_speed(system) -> float:
    return reference_clock(system.reference_pendulum, system.gravity).v_P


# (1) The fixed-pivot clock -------------------------------------------------------------------

def test_fixed_pivot_crossings_every_half_damped_period_and_return_map():
    assembled, ref = fixed_pivot()
    omega_d = math.sqrt(ref.omega_n**2 - ref.omega_decay**2)
    v0 = 0.5 * ref.v_P                    # off the limit cycle: the map is exercised
    n_cross = 200
    t_end = (n_cross + 0.37) * math.pi / omega_d
    run = integrate(assembled, [0.0, v0], t_end)

    assert isinstance(run, OracleRun)
    assert len(run.times) == n_cross      # no re-fired root at a restart, none at t = 0
    k = np.arange(1, n_cross + 1)
    assert np.max(np.abs(run.times - k * math.pi / omega_d)) < 1e-9
    assert np.all(np.diff(run.times) > 0)
    assert np.all(run.clocks == 0) and np.all(run.fired)
    assert np.array_equal(np.sign(run.velocity_before), -((-1.0) ** (k + 1)))  # −, +, −, …

    # v⁺_{j+1} = e^{−π tan γ} v⁺_j + Δv from v⁺_0 = v0 (no firing at the start).
    v_plus = v0
    for v_before in run.velocity_before:
        expected = ref.multiplier * v_plus
        assert abs(v_before) == pytest.approx(expected, rel=1e-10)
        v_plus = expected + ref.velocity_jump

    # Final state: x = ±(v⁺/ω_d) e^{−ω_decay τ} sin(ω_d τ) since the last crossing.
    tau = t_end - n_cross * math.pi / omega_d
    sign = 1.0 if n_cross % 2 == 0 else -1.0
    x = sign * v_plus / omega_d * math.exp(-ref.omega_decay * tau) * math.sin(omega_d * tau)
    xdot = sign * v_plus * math.exp(-ref.omega_decay * tau) * (
        math.cos(omega_d * tau) - ref.omega_decay / omega_d * math.sin(omega_d * tau))
    np.testing.assert_allclose(run.final_state, [x, xdot], rtol=1e-9, atol=1e-12 * ref.x_A)


def test_fixed_pivot_min_speed_counts_crossings_without_firing():
    assembled, ref = fixed_pivot()
    omega_d = math.sqrt(ref.omega_n**2 - ref.omega_decay**2)
    v0 = ref.v_P
    run = integrate(assembled, [0.0, v0], 20.5 * math.pi / omega_d, min_speed=[2 * v0])
    assert len(run.times) == 20 and not run.fired.any()
    k = np.arange(1, 21)
    np.testing.assert_allclose(np.abs(run.velocity_before), v0 * ref.multiplier**k, rtol=1e-10)
    # Threshold between the speeds: the first crossings fire, later (slower) ones not.
    run = integrate(assembled, [0.0, 3 * v0], 40.5 * math.pi / omega_d, min_speed=[2.5 * v0])
    assert run.fired[0] and not run.fired[-1]
    assert np.all(run.fired == (np.abs(run.velocity_before) >= 2.5 * v0))
    first_off = np.argmin(run.fired)      # once below the threshold, a free decay
    assert not run.fired[first_off:].any()
    np.testing.assert_allclose(np.abs(run.velocity_before[first_off:]),
                               abs(run.velocity_before[first_off]) * ref.multiplier**np.arange(40 - first_off),
                               rtol=1e-10)


def test_starting_off_zero_and_at_rest():
    """x0 > 0 at rest: the first crossing, a quarter damped period on, is a downward one."""
    assembled, ref = fixed_pivot()
    omega_d = math.sqrt(ref.omega_n**2 - ref.omega_decay**2)
    run = integrate(assembled, [ref.x_A, 0.0], 2.0)
    # x = x0 e^{−σt}(cos ω_d t + σ/ω_d sin ω_d t) vanishes at ω_d t = π − atan(ω_d/σ).
    t1 = (math.pi - math.atan2(omega_d, ref.omega_decay)) / omega_d
    assert run.times[0] == pytest.approx(t1, abs=1e-10)
    assert run.velocity_before[0] < 0
    np.testing.assert_allclose(np.diff(run.times), math.pi / omega_d, atol=1e-10)


def test_pendulum_at_rest_at_zero_is_undetermined_until_it_moves():
    """Two uncoupled clocks (fixed support): clock 2 at rest at x = 0 never crosses; on a
    sliding support the same start sets it moving, and it crosses and fires like clock 1."""
    pendulum = hs.preset("fixed-pivot").reference_pendulum
    uncoupled = hs.assemble(hs.System(clocks=(hs.Clock(pendulum), hs.Clock(pendulum))))
    _, ref = fixed_pivot()
    omega_d = math.sqrt(ref.omega_n**2 - ref.omega_decay**2)
    run = integrate(uncoupled, [0.0, 0.0, ref.v_P, 0.0], 10.5 * math.pi / omega_d)
    assert np.all(run.clocks == 0) and len(run.times) == 10
    assert run.final_state[1] == 0.0 and run.final_state[3] == 0.0
    assert not integrate(uncoupled, np.zeros(4), 3.0).times.size

    system = hs.preset("table1-identical")
    coupled = hs.assemble(system)
    run = integrate(coupled, [0.0, 0.0, 0.0, limit_cycle_speed(system), 0.0, 0.0], 8.0)
    assert np.count_nonzero(run.clocks == 1) >= 10 and run.fired.all()
    two = run.velocity_before[run.clocks == 1]
    assert np.all(np.sign(two[1:]) == -np.sign(two[:-1]))   # alternating: no crossing lost


# (2) No impulse: the free motion is expm(A t) z0 --------------------------------------------

@pytest.mark.parametrize("name", ["table1-sluggish", "table2-sluggish"])
def test_zero_impulse_equals_matrix_exponential(name):
    system = hs.preset(name)
    assembled = hs.assemble(system)
    free = replace(assembled, impulses=np.zeros_like(assembled.impulses))
    n = assembled.size
    v = limit_cycle_speed(system)
    rng = np.random.default_rng(7)
    z0 = np.concatenate([rng.uniform(-1, 1, n) * v / (2 * np.pi), rng.uniform(-1, 1, n) * v])
    t_end = 12.3
    run = integrate(free, z0, t_end)
    a = state_matrix(assembled)
    scale = np.abs(z0).max()
    np.testing.assert_allclose(run.final_state, expm(a * t_end) @ z0, rtol=0, atol=1e-9 * scale)
    # The recorded crossings are zeros of the exact motion, with its velocities.
    assert len(run.times) > 20 and run.fired.all()
    for t, i, v_before in zip(run.times, run.clocks, run.velocity_before):
        z = expm(a * t) @ z0
        p = assembled.pendulum_index[i]
        assert abs(z[p]) < 1e-10 * scale
        assert v_before == pytest.approx(z[n + p], rel=1e-8)


# (3) Exactly anti-phase identical clocks: the support never moves ---------------------------

@pytest.mark.parametrize("t_end", [10.2, 30.7])
def test_antiphase_pair_leaves_support_at_rest(t_end):
    system = hs.preset("table1-identical")
    assembled = hs.assemble(system)
    assert assembled.coordinates == ("x1", "x2", "y")
    v = limit_cycle_speed(system)
    z0 = np.array([0.0, 0.0, 0.0, v, -v, 0.0])
    run = integrate(assembled, z0, t_end)
    q, qdot = run.final_state[:3], run.final_state[3:]
    assert abs(assembled.momentum @ qdot) < 1e-12
    assert abs(q[2]) < 1e-14 and abs(qdot[2]) < 1e-13      # the support stays at rest
    assert q[0] == pytest.approx(-q[1], abs=1e-14) and qdot[0] == pytest.approx(-qdot[1], abs=1e-13)
    # Crossings come in simultaneous pairs, both fired, in opposite directions.
    assert len(run.times) % 2 == 0 and len(run.times) >= 20
    np.testing.assert_allclose(run.times[0::2], run.times[1::2], rtol=0, atol=1e-12)
    assert np.all(np.sort(np.stack([run.clocks[0::2], run.clocks[1::2]]), axis=0) == [[0], [1]])
    np.testing.assert_allclose(run.velocity_before[0::2], -run.velocity_before[1::2], rtol=1e-12)
    assert run.fired.all()


# (4) An escapement firing conserves the total horizontal momentum on a moving support -------

@pytest.mark.parametrize("name", MOVING_SUPPORT)
def test_every_firing_conserves_momentum(name):
    system = hs.preset(name)
    assembled = hs.assemble(system)
    rng = np.random.default_rng(3)
    qdot = rng.normal(size=assembled.size) * limit_cycle_speed(system)
    for i in range(assembled.n_clocks):
        for d in (-1, 1):
            jump = np.linalg.solve(assembled.mass, assembled.impulses[i] * d)   # by hand
            np.testing.assert_allclose(kick(assembled, qdot, [i], [d]), qdot + jump, rtol=1e-13, atol=0)
            assert abs(assembled.momentum @ jump) < 1e-12 * np.abs(assembled.momentum) @ np.abs(jump)
    both = kick(assembled, qdot, range(assembled.n_clocks), [1, -1][:assembled.n_clocks])
    assert assembled.momentum @ both == pytest.approx(assembled.momentum @ qdot, rel=1e-12)


@pytest.mark.parametrize("name", ["sliding-pivot", "table2-sluggish"])
def test_oracle_firing_matches_a_hand_applied_impulse(name):
    """Runs stopped δ before and δ after an oracle crossing, carried to the crossing by expm:
    the jump is M⁻¹ I d (applied by hand here) and leaves the momentum unchanged."""
    system = hs.preset(name)
    assembled = hs.assemble(system)
    n = assembled.size
    a = state_matrix(assembled)
    v = limit_cycle_speed(system)
    z0 = np.zeros(2 * n)
    z0[assembled.pendulum_index[0]] = 0.4 * v / (2 * np.pi)
    z0[n + assembled.pendulum_index[-1]] = -0.7 * v
    probe = integrate(assembled, z0, 6.0)
    assert len(probe.times) >= 6
    delta = 1e-6
    for k in (2, 5):
        t_k, i, v_k = probe.times[k], probe.clocks[k], probe.velocity_before[k]
        before = integrate(assembled, z0, t_k - delta)
        after = integrate(assembled, z0, t_k + delta)
        assert len(before.times) == k and len(after.times) == k + 1
        z_minus = expm(a * delta) @ before.final_state      # at t_k, just before the firing
        z_plus = expm(-a * delta) @ after.final_state       # at t_k, just after
        jump = np.linalg.solve(assembled.mass, assembled.impulses[i] * np.sign(v_k))
        np.testing.assert_allclose(z_plus[:n], z_minus[:n], rtol=0, atol=1e-15)
        np.testing.assert_allclose(z_plus[n:] - z_minus[n:], jump, rtol=0, atol=1e-12 * np.abs(jump).max())
        p_minus = assembled.momentum @ z_minus[n:]
        p_plus = assembled.momentum @ z_plus[n:]
        pendulum_part = assembled.impulses[i].max()          # what a non-conserving kick would add
        assert abs(p_plus - p_minus) < 1e-12 * pendulum_part * np.abs(assembled.momentum).sum()

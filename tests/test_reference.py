"""The fixed-pivot clock (Sec. 3): Eqs. (3), (8), (9) against a direct integration of Eq. (1)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp

from huygens_sync import Pendulum, preset
from huygens_sync.system.reference import limit_cycle_speed, reference_clock

G = 9.80665


def half_cycle(pendulum, speed):
    """Integrate Eq. (1) from x = 0, ẋ = speed > 0 to the next zero crossing; return (|ẋ|, max x, t)."""
    m_eff = pendulum.mass * (1 + pendulum.alpha)
    c, k = pendulum.c_pivot + pendulum.c_air, pendulum.mass * G / pendulum.length

    def rhs(t, z):
        return [z[1], -(c * z[1] + k * z[0]) / m_eff]

    def crossing(t, z):
        return z[0]

    crossing.direction, crossing.terminal = -1, True
    period = 2 * math.pi / math.sqrt(k / m_eff)
    sol = solve_ivp(rhs, (0, period), [0.0, speed], method="DOP853", rtol=1e-12, atol=1e-15,
                    events=crossing, dense_output=True)
    t_end = sol.t_events[0][0]
    ts = np.linspace(0, t_end, 4001)
    return abs(sol.y_events[0][0][1]), sol.sol(ts)[0].max(), t_end


pendulums = st.builds(
    Pendulum, mass=st.floats(0.1, 10), length=st.floats(0.05, 2.0), alpha=st.floats(0, 0.5),
    c_pivot=st.floats(1e-4, 0.05), c_air=st.floats(1e-4, 0.05), impulse=st.floats(1e-4, 1e-2))


@settings(max_examples=25, deadline=None)
@given(pendulums)
def test_return_map_fixed_point_and_multiplier(pendulum):
    ref = reference_clock(pendulum, G)
    after, amplitude, t_half = half_cycle(pendulum, ref.v_P)
    assert math.isclose(after + ref.velocity_jump, ref.v_P, rel_tol=1e-9)      # closed orbit, Eq. 8
    assert math.isclose(amplitude, ref.x_A, rel_tol=1e-6)                       # Eq. 9
    assert math.isclose(2 * t_half, ref.period, rel_tol=1e-9)                   # T_nd of Eq. 3
    perturbed, _, _ = half_cycle(pendulum, 1.3 * ref.v_P)
    slope = (perturbed + ref.velocity_jump - ref.v_P) / (0.3 * ref.v_P)
    assert math.isclose(slope, ref.multiplier, rel_tol=1e-8)


def test_paper_nondimensional_values():
    """Sec. 4.2: sin γ_pend = 0.005, 1 s nominal period; v_P/Δv = 1/(1 - e^{-π tan γ})."""
    ref = reference_clock(preset("fixed-pivot").reference_pendulum, G)
    assert ref.sin_gamma == pytest.approx(0.005, rel=1e-12)
    assert ref.omega_n == pytest.approx(2 * math.pi, rel=1e-12)
    assert ref.v_P / ref.velocity_jump == pytest.approx(1 / (1 - math.exp(-math.pi * math.tan(math.asin(0.005)))))
    # Sec. 3: the first-iteration approximation v_P ≈ ω_n I/(c_pivot + c_air)·2/π is close at small γ.
    p = preset("fixed-pivot").reference_pendulum
    assert ref.v_P == pytest.approx(ref.omega_n * p.impulse / (p.c_pivot + p.c_air) * 2 / math.pi, rel=1e-2)


def test_limit_cycle_speed_small_friction_limit():
    assert limit_cycle_speed(1.0, 1e-6) == pytest.approx(1 / (math.pi * 1e-6), rel=1e-5)

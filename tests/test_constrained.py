"""Modally constrained single-DOF systems (Sec. 4.6)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from huygens_sync import analyze, preset
from huygens_sync.analysis.constrained import constrained_motion, halfway_direction
from huygens_sync.analysis.escapement import velocity_change_direction


def test_x_axis_of_any_system_is_the_fixed_pivot_clock():
    """Constrained to x alone, Eq. (1) returns: exactly v_P for the average pendulum."""
    for name in ("sliding-pivot", "table1-identical", "table2-identical"):
        a = analyze(preset(name))
        axis = np.eye(a.assembled.size)[0]
        assert a.constrain(axis).velocity[0] == pytest.approx(1.0, rel=1e-12)


def test_fig6_directions_order_the_speeds():
    """Sec. 4.6: speed 1.0 along x, less along Δẋ, least along x(2); half-way lies between."""
    a = analyze(preset("sliding-pivot"))
    mode = a.modes.vectors[:, 1]
    kick = velocity_change_direction(a.assembled)
    speed = lambda d: abs(a.constrain(d).velocity[0])
    halfway = halfway_direction(mode, kick, a.assembled)
    assert 1.0 > speed(kick) > speed(halfway) > speed(mode)


@settings(max_examples=40, deadline=None)
# components below 1e-9 are set to zero: a subnormal one would underflow when scaled
@given(st.lists(st.floats(-3, 3).map(lambda v: 0.0 if abs(v) < 1e-9 else v), min_size=3, max_size=3)
       .filter(lambda v: abs(v[0]) + abs(v[2]) > 1e-3),
       st.floats(1e-3, 1e3), st.booleans())
def test_velocity_does_not_depend_on_length_or_sign_of_direction(direction, scale, flip):
    assembled = analyze(preset("table1-sluggish")).assembled
    d = np.array(direction)
    base = constrained_motion(assembled, d)
    other = constrained_motion(assembled, (-scale if flip else scale) * d)
    if base.velocity is None:
        assert other.velocity is None
    else:
        np.testing.assert_allclose(other.velocity, (-1 if flip else 1) * base.velocity, rtol=1e-10, atol=1e-15)


def test_no_pendulum_motion_means_no_limit_cycle():
    assembled = analyze(preset("sliding-pivot")).assembled
    assert constrained_motion(assembled, np.array([0.0, 1.0])).velocity is None


def test_closed_form_for_identical_opposite_mode():
    """Table 1 identical, mode {1, 0, -1}: m_s, c_s, k_s scale together, so speed = v_P exactly."""
    a = analyze(preset("table1-identical"))
    np.testing.assert_allclose(a.constrained[1].velocity, [1.0, -1.0, 0.0], atol=1e-12)


def test_bad_direction_is_rejected():
    assembled = analyze(preset("sliding-pivot")).assembled
    for bad in ([0.0, 0.0], [1.0, math.nan], [1.0, 2.0, 3.0]):
        with pytest.raises(ValueError, match="direction"):
            constrained_motion(assembled, np.array(bad))

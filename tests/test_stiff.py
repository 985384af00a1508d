"""The kernel on valid but extreme systems: a clock decaying to zero, stiff systems.

The truths are the closed-form free decay of a fixed-pivot clock, and the solve_ivp oracle of
``tests/oracle.py`` (implicit Radau for stiff systems, which it integrates in seconds).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

import huygens_sync as hs


def nearly_critical_clock() -> hs.System:
    """A fixed-pivot clock damped to 0.99 of critical whose escapement needs 0.02 m/s."""
    base = hs.preset("fixed-pivot")
    clock = base.clocks[0]
    pendulum = replace(clock.pendulum, c_pivot=6.28, c_air=6.28)
    return replace(base, clocks=(replace(clock, pendulum=pendulum, escapement=hs.Escapement(min_speed=0.02)),))


# (1) A clock decaying to zero ----------------------------------------------------------------

def test_clock_whose_free_decay_underflows_runs_to_the_end_like_the_closed_form():
    """Started at 0.01 m/s it never fires; each swing loses a factor 3e-10 of its speed, so
    after ~110 s the motion underflows to zero.  The crossings are those of the free decay,
    x = (v0/ω_d) e^{−σt} sin ω_d t (every π/ω_d, speed v0 e^{−σt}), as long as they are
    normal numbers; the run ends at t_end with the state zero."""
    system = nearly_critical_clock()
    pendulum = system.clocks[0].pendulum
    m_eff = pendulum.mass * (1.0 + pendulum.alpha)
    sigma = (pendulum.c_pivot + pendulum.c_air) / (2.0 * m_eff)
    omega_d = math.sqrt(system.gravity / (pendulum.length * (1.0 + pendulum.alpha)) - sigma**2)
    v0, periods = 0.01, 20.0
    run = hs.simulate(system, periods=periods, initial=[0.0, v0], trajectory_periods=0)
    t_end = periods * run.reference.period
    times = math.pi / omega_d * np.arange(1, math.floor(t_end * omega_d / math.pi) + 1)
    speeds = v0 * np.exp(-sigma * times)
    normal = int(np.count_nonzero(speeds > 1e-290))
    assert speeds[-1] < 1e-320 and 25 < normal < len(times)      # the decay underflows

    c = run.crossings
    assert normal <= len(c) <= len(times)
    np.testing.assert_allclose(c.time[:normal], times[:normal], rtol=1e-12)
    np.testing.assert_allclose(c.speed_before[:normal], speeds[:normal], rtol=1e-9)
    assert not c.fired.any()
    assert np.abs(run.final_state).max() < 1e-300                    # zero but for subnormal round-off
    clock = run.diagnostics.clocks[0]
    assert clock.stopped and clock.firings == 0

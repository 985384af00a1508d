"""Locked states with an escapement that needs a minimum crossing speed (Sec. 7.2)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import huygens_sync as hs


def with_min_speed(system, speed):
    return replace(system, clocks=tuple(replace(c, escapement=hs.Escapement(min_speed=speed)) for c in system.clocks))


@pytest.fixture(scope="module")
def sluggish():
    system = hs.preset("table1-sluggish")
    return system, hs.assemble(system).reference_clock.v_P


def test_the_margin_is_the_slowest_crossing_above_the_threshold(sluggish):
    """The margin against min_speed equals the slowest pre-firing speed a long simulation of the
    locked state records, minus the threshold (units of v_P)."""
    system, v_P = sluggish
    limited = with_min_speed(system, 0.5 * v_P)
    orbit = hs.find_orbit(limited, phases=180.0)
    run = hs.simulate(limited, periods=2000, phases=180.0)
    late = run.crossings.time > 0.9 * run.crossings.time[-1]
    slowest = run.crossings.speed_before[late].min() / v_P
    assert orbit.min_speed_margin == pytest.approx(slowest - 0.5, abs=1e-6)
    assert hs.find_orbit(system, phases=180.0).min_speed_margin == np.inf


def test_above_the_slowest_crossing_nothing_locks_and_the_census_says_why(sluggish):
    system, v_P = sluggish
    orbit = hs.find_orbit(system, phases=180.0)
    slowest = min(f.speed_before for f in orbit.firings)
    census = hs.locked_states(with_min_speed(system, 1.01 * slowest), starts=6)
    assert census.orbits == ()
    assert "a clock stopped" in census.evidence()
    assert set(census.failures) <= {"not a 1:1 lock", "a clock does not run", "Newton's method did not converge"}


def test_capped_basin_runs_warn(monkeypatch):
    """When the default basin run would have to be longer than the cap, the census says so with
    the package's own warning (an error in the test suite unless expected)."""
    from huygens_sync.orbits import census as census_module

    monkeypatch.setattr(census_module, "MAX_BASIN_PERIODS", 300.0)
    with pytest.warns(hs.HuygensSyncWarning, match="capped at 300 periods"):
        result = hs.locked_states(hs.preset("table3-identical"), starts=4, basins=2)
    assert result.basins.periods == 300.0

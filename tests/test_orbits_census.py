"""Tests of orbits/census.py (locked_states) against simulations and the return map of
:mod:`return_map` (built from ``simulate`` alone)."""

from __future__ import annotations

import itertools
import re
from functools import lru_cache

import numpy as np
import pytest

import huygens_sync as hs
from huygens_sync.simulation.diagnostics import wrap_degrees

from return_map import return_map, state_scale

BASIN_STARTS = 40


@lru_cache(maxsize=None)
def table3_identical_census() -> hs.Census:
    return hs.locked_states(hs.preset("table3-identical"), basins=BASIN_STARTS)


@lru_cache(maxsize=None)
def table3_sluggish_census() -> hs.Census:
    return hs.locked_states(hs.preset("table3-sluggish"))


def test_identical_heavy_support_has_both_stable_states_and_two_unstable_ones_between():
    census = table3_identical_census()
    labels = sorted(orbit.label for orbit in census.stable)
    assert labels == ["anti-phase", "in-phase"]
    unstable = [orbit for orbit in census.orbits if not orbit.stable]
    assert len(unstable) == 2
    phases = sorted(orbit.phase_difference_deg[0] for orbit in unstable)
    assert -180.0 < phases[0] < -1.0 and 1.0 < phases[1] < 180.0
    assert phases[0] == pytest.approx(-phases[1], rel=1e-9)       # swapping identical clocks
    for orbit in census.orbits:                                    # fixed points of the simulated map
        image = return_map(orbit.system, orbit.section_state, orbit.section_offset)
        assert np.abs((image - orbit.section_state) / state_scale(orbit.system)).max() <= 1e-9


def test_basins_put_every_start_in_a_stable_state_and_the_fractions_sum_to_one():
    census = table3_identical_census()
    basins = census.basins
    assert len(basins.outcome) == BASIN_STARTS
    stable = [k for k, orbit in enumerate(census.orbits) if orbit.stable]
    assert set(basins.outcome) <= {f"orbit {k}" for k in stable}
    fractions = [census.basin_fraction(k) for k in stable]
    assert all(0.0 < f < 1.0 for f in fractions)                  # both basins are reached
    assert sum(fractions) == pytest.approx(1.0, abs=1e-12)
    assert all(census.basin_fraction(k) is None for k, orbit in enumerate(census.orbits) if not orbit.stable)


def test_a_basin_start_simulated_alone_locks_into_the_state_it_was_assigned():
    census = table3_identical_census()
    basins = census.basins
    for k, orbit in enumerate(census.orbits):
        if not orbit.stable:
            continue
        start = basins.outcome.index(f"orbit {k}")            # the first start in its basin
        run = hs.simulate(census.system, periods=basins.periods, phases=basins.start_lags_deg[start].tolist(),
                          trajectory_periods=0, turning_points=False)
        assert run.diagnostics.sync.locked
        gap = wrap_degrees(np.subtract(run.diagnostics.sync.phase_difference_deg, orbit.phase_difference_deg))
        assert np.abs(gap).max() <= 5.0


def test_census_merges_duplicates():
    census = table3_identical_census()
    assert census.guesses * 2 > len(census.orbits)             # many attempts, few states
    for a, b in itertools.combinations(census.orbits, 2):
        gap = wrap_degrees(np.subtract(a.phase_difference_deg, b.phase_difference_deg))
        assert np.abs(gap).max() > 1e-3


def test_sluggish_heavy_support_has_no_locked_state_and_says_so():
    census = table3_sluggish_census()
    assert census.orbits == () and census.to_dict()["found"] == 0
    attempts = re.search(r"(\d+) of (\d+) attempts found no 1:1 lock", census.evidence())
    assert attempts and attempts[1] == attempts[2] == str(2 * census.guesses)
    assert sum(census.failures.values()) == 2 * census.guesses
    run = hs.simulate(census.system, periods=3000, trajectory_periods=0, turning_points=False)
    assert run.diagnostics.sync.state == "drifting"            # the simulation agrees

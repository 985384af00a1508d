"""The flow's precomputed maps and Taylor degree against scipy's expm and a direct sum."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

import huygens_sync as hs
from huygens_sync.simulate.flow import CELLS, TAYLOR_TOLERANCE, _well_scaled, make_flow
from huygens_sync.system.assemble import state_matrix

CASES = ("fixed-pivot", "table1-identical", "table1-sluggish", "table2-sluggish", "table3-identical")


@pytest.mark.parametrize("name", CASES)
def test_cell_maps_are_the_matrix_exponential(name):
    assembled = hs.assemble(hs.preset(name))
    flow = make_flow(assembled)
    matrix = state_matrix(assembled)
    assert flow.cell_maps.shape == (CELLS + 1, *matrix.shape)
    for j in range(CELLS + 1):
        exact = expm(matrix * j * flow.cell)
        # column by column, relative to the column's size (q and q̇ columns differ by ~ρ)
        error = np.abs(flow.cell_maps[j] - exact).max(axis=0) / np.abs(exact).max(axis=0)
        assert error.max() < (1e-13 if j < CELLS else 1e-14), j


@pytest.mark.parametrize("name", CASES)
def test_step_is_the_step_angle_of_the_fastest_mode(name):
    assembled = hs.assemble(hs.preset(name))
    flow = make_flow(assembled, step_angle=0.5)
    rho = np.abs(np.linalg.eigvals(state_matrix(assembled))).max()
    assert flow.step * rho == pytest.approx(0.5, rel=1e-12)


@pytest.mark.parametrize("name", CASES)
def test_taylor_degree_is_the_first_with_negligible_terms(name):
    assembled = hs.assemble(hs.preset(name))
    flow = make_flow(assembled)
    matrix = state_matrix(assembled)
    rho = np.abs(np.linalg.eigvals(matrix)).max()
    _, scaled = _well_scaled(matrix, rho)
    power = np.linalg.matrix_power(scaled * flow.cell, flow.taylor_order)
    assert np.linalg.norm(power) / math.factorial(flow.taylor_order) < TAYLOR_TOLERANCE
    previous = np.linalg.matrix_power(scaled * flow.cell, flow.taylor_order - 1)
    assert flow.taylor_order == 4 or np.linalg.norm(previous) / math.factorial(flow.taylor_order - 1) >= TAYLOR_TOLERANCE

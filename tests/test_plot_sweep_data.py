"""Sweep data (plot.sweep_data): what the maps show is what the sweep store holds."""

from collections import Counter

import numpy as np
import pytest
import xarray as xr

from huygens_sync.plot import sweep_data as sd

from sweep_stores import STATES, VERDICTS, ZARR_V3_NOTE, sweep_1d, sweep_2d


def test_decode_categorical_from_the_cf_attributes():
    v = xr.DataArray(np.array([[0, 5], [3, 9]], np.int8), dims=("a", "b"),
                     attrs={"flag_values": [0, 3, 5], "flag_meanings": "x yy zzz"})
    assert sd.categories(v) == ("x", "yy", "zzz")
    assert sd.decode_categorical(v).tolist() == [["x", "zzz"], ["yy", ""]]
    masked = v.astype(float).where(v != 9)                   # a fill value masked to NaN
    masked.attrs = v.attrs
    assert sd.decode_categorical(masked).tolist() == [["x", "zzz"], ["yy", ""]]
    with pytest.raises(ValueError, match="flag_meanings"):
        sd.categories(xr.DataArray([0], dims="a", name="plain"))


def test_agreement_logic():
    pairs = {("synchronize", "anti-phase"): "agree", ("synchronize", "in-phase"): "agree",
             ("synchronize", "locked"): "agree", ("synchronize", "drifting"): "disagree",
             ("synchronize", "stopped"): "disagree", ("synchronize", "running"): "uncertain",
             ("no-synchronization", "drifting"): "agree", ("no-synchronization", "stopped"): "agree",
             ("no-synchronization", "anti-phase"): "disagree", ("no-synchronization", "locked"): "disagree",
             ("no-synchronization", "running"): "uncertain", ("uncertain", "locked"): "uncertain",
             ("uncertain", "drifting"): "uncertain", ("not-applicable", "stopped"): "disagree",
             ("not-applicable", "running"): "agree",
             ("", "locked"): "", ("synchronize", ""): ""}
    verdicts, states = zip(*pairs)
    assert sd.agreement(verdicts, states).tolist() == list(pairs.values())
    # the report's rows follow the same rule (it was written twice, and the copies disagreed)
    from huygens_sync.report.theory_vs_simulation import TheoryVsSimulation
    for (verdict, state), expected in pairs.items():
        if verdict and state:
            row = TheoryVsSimulation("case", "start", verdict, 1, "opposite", None, state, None, None, (), None)
            assert row.agrees == {"agree": True, "disagree": False, "uncertain": None}[expected]


def test_most_common_breaks_ties_in_flag_order_and_ignores_missing():
    order = ("a", "b", "c")
    names = np.array([["b", "c", "c"], ["c", "b", ""], ["", "", ""], ["b", "a", "c"]])
    assert sd.most_common(names, order).tolist() == ["c", "b", "", "a"]
    assert sd.category_counts(names, order).tolist() == [[0, 1, 2], [0, 1, 1], [0, 0, 0], [1, 1, 1]]


def test_log_spacing_detection_and_cell_edges():
    assert sd.is_log_spaced(np.geomspace(0.1, 100, 4))
    assert sd.is_log_spaced([0.5, 1.0, 2.0])
    for linear in ([1, 2, 3, 4], [100, 101, 102], [0.1, 10], [-1, -2, -4], [0, 1, 2], [1, 1, 1]):
        assert not sd.is_log_spaced(linear), linear
    np.testing.assert_allclose(sd.cell_edges([1, 2, 4]), [0.5, 1.5, 3, 5])
    np.testing.assert_allclose(sd.cell_edges([1, 10, 100], log=True), [10 ** -0.5, 10 ** 0.5, 10 ** 1.5, 10 ** 2.5])
    np.testing.assert_allclose(sd.cell_edges([2.0]), [1.0, 3.0])


def test_axes_labels_units_factors_and_log():
    mass, damping = (sd.sweep_axis(sweep_2d(), d) for d in ("support_mass", "support_damping"))
    assert (mass.label, mass.log) == ("support.mass (kg)", True)
    assert (damping.label, damping.log) == ("support.damping (N s/m)", False)
    length = sd.sweep_axis(sweep_1d(), "clock_2_pendulum_length")
    assert length.label == "clock.2.pendulum.length (× base 0.25 m)"
    np.testing.assert_allclose(length.values, [0.98, 0.99, 1.0, 1.01, 1.02])
    assert sd.sweep_axes(sweep_2d()) == ("support_mass", "support_damping")


def test_sweep_map_data_decodes_the_store():
    ds = sweep_2d()
    meanings = STATES.split()
    data = sd.sweep_map_data(ds)
    codes = ds["verdict"].values
    states = ds["state"].values
    done = ds["done"].values
    assert data.done.tolist() == done.tolist() and data.n_starts == 3
    for i in range(4):
        for j in range(3):
            if not done[i, j]:
                assert data.verdict[i, j] == data.state[i, j] == data.agreement[i, j] == ""
                continue
            assert data.verdict[i, j] == VERDICTS.split()[codes[i, j]]
            count = Counter(meanings[c] for c in states[i, j])
            top = max(count.values())
            assert data.state[i, j] == next(s for s in meanings if count.get(s) == top)
    assert data.agreement.tolist() == sd.agreement(data.verdict, data.state).tolist()
    one = sd.sweep_map_data(ds, start=1)
    assert one.start == 1 and one.start_label == "start 1 (90°)"
    assert one.state[0, 0] == meanings[states[0, 0, 1]]
    np.testing.assert_array_equal(one.codes("state")[0], [meanings.index(s) if s else np.nan for s in one.state[0]])
    with pytest.raises(ValueError, match="3 start"):
        sd.sweep_map_data(ds, start=3)


def test_sweep_map_data_sorts_the_axes():
    ds = sweep_2d().isel(support_mass=[2, 0, 3, 1])
    data, reference = sd.sweep_map_data(ds), sd.sweep_map_data(sweep_2d())
    np.testing.assert_allclose(data.axes[0].values, np.geomspace(0.1, 100.0, 4))
    assert data.verdict.tolist() == reference.verdict.tolist()
    assert data.done.tolist() == reference.done.tolist()


def test_basin_fractions():
    ds = sweep_2d()
    basins = sd.basin_fractions(ds)
    assert basins.states == tuple(STATES.split()) and basins.fractions.shape == (4, 3, 6)
    done = ds["done"].values
    np.testing.assert_allclose(basins.fractions[done].sum(axis=-1), 1.0)
    assert np.isnan(basins.fractions[~done]).all()
    states = ds["state"].values
    for k in range(6):
        np.testing.assert_allclose(basins.fractions[0, 0, k], np.mean(states[0, 0] == k))
    np.testing.assert_allclose(basins.fraction_most_common[done], basins.fractions[done].max(axis=-1))
    assert basins.most_common[1, 2] == "" and np.isnan(basins.fraction_most_common[1, 2])


@ZARR_V3_NOTE
def test_zarr_round_trip_keeps_the_categories(tmp_path):
    store = tmp_path / "s.zarr"
    ds = sweep_2d()
    ds.to_zarr(store)
    with xr.open_zarr(store) as back:
        a, b = sd.sweep_map_data(back), sd.sweep_map_data(ds)
        assert a.verdict.tolist() == b.verdict.tolist() and a.state.tolist() == b.state.tolist()
        np.testing.assert_allclose(sd.basin_fractions(back).fractions, sd.basin_fractions(ds).fractions)

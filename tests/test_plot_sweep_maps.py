"""Sweep maps (plot.sweep_maps): what is drawn is what the sweep store holds."""

from collections import Counter

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

from huygens_sync.plot import sweep_maps as sm  # noqa: E402

VERDICTS = "synchronize no-synchronization uncertain not-applicable"
PHASES = "same opposite mixed single"
STATES = "anti-phase in-phase locked drifting stopped running"
ZARR_V3_NOTE = pytest.mark.filterwarnings("ignore:Consolidated metadata is currently not part")


def _categorical(codes, dims, meanings):
    n = len(meanings.split())
    return xr.Variable(dims, np.asarray(codes, dtype=np.int8),
                       attrs={"flag_values": np.arange(n, dtype=np.int8), "flag_meanings": meanings})


def make_sweep(axes, *, starts=(0.0,), not_done=(), n_clocks=2, seed=0, factors=None):
    """A synthetic sweep store following the runner's contract.

    ``axes``: {parameter path: (values, units)}; ``factors``: {parameter path: factors} for
    axes given as factors; ``not_done``: index tuples of the points not computed.
    """
    rng = np.random.default_rng(seed)
    dims = tuple(axes)
    shape = tuple(len(v) for v, _ in axes.values())
    n_starts = len(starts)
    point, per_start = dims, dims + ("start",)
    coords = {d: xr.Variable(d, np.asarray(v, float), attrs={"units": u}) for d, (v, u) in axes.items()}
    for d, f in (factors or {}).items():
        coords[f"{d}_factor"] = xr.Variable(d, np.asarray(f, float))
    coords["start_phase_deg"] = xr.Variable("start", np.asarray(starts, float), attrs={"units": "deg"})
    coords["clock"] = np.arange(1, n_clocks + 1)
    coords["other_clock"] = np.arange(2, n_clocks + 1)
    done = np.ones(shape, bool)
    for index in not_done:
        done[index] = False
    state = rng.integers(0, 6, shape + (n_starts,))
    locked = np.isin(state, [0, 1, 2])
    data = {
        "verdict": _categorical(rng.integers(0, 4, shape), point, VERDICTS),
        "predicted_phase": _categorical(rng.integers(0, 4, shape), point, PHASES),
        "predicted_mode": xr.Variable(point, rng.integers(1, 4, shape)),
        "decay_rate_ratio": xr.Variable(point, rng.uniform(0.5, 2, shape)),
        "speed_ratio": xr.Variable(point, rng.uniform(0.5, 2, shape)),
        "state": _categorical(state, per_start, STATES),
        "locked": xr.Variable(per_start, locked),
        "lock_time_periods": xr.Variable(per_start, np.where(locked, rng.uniform(10, 500, state.shape), np.nan)),
        "rate_seconds_per_day": xr.Variable(per_start, rng.normal(0, 5, state.shape)),
        "phase_difference_deg": xr.Variable(per_start + ("other_clock",),
                                            rng.uniform(-180, 180, state.shape + (n_clocks - 1,))),
        "frequency_ratio": xr.Variable(per_start + ("clock",), rng.uniform(0.99, 1.01, state.shape + (n_clocks,))),
        "peak_speed_ratio": xr.Variable(per_start + ("clock",), rng.uniform(0.9, 1.1, state.shape + (n_clocks,))),
        "stopped": xr.Variable(per_start + ("clock",), np.zeros(state.shape + (n_clocks,), bool)),
        "done": xr.Variable(point, done),
    }
    return xr.Dataset(data, coords=coords)


def sweep_1d():
    factors = np.array([0.98, 0.99, 1.0, 1.01, 1.02])
    return make_sweep({"clock.2.pendulum.length": (0.25 * factors, "m")}, factors={"clock.2.pendulum.length": factors},
                      seed=1)


def sweep_2d(seed=2):
    return make_sweep({"support.mass": (np.geomspace(0.1, 100.0, 4), "kg"),
                       "support.damping": (np.linspace(0.5, 1.5, 3), "N s/m")},
                      starts=(0.0, 90.0, 180.0), not_done=[(1, 2)], seed=seed)


@pytest.fixture
def fig():
    figure = plt.figure(layout="constrained")
    yield figure
    plt.close(figure)


@pytest.fixture
def ax(fig):
    return fig.subplots()


def _mesh(ax, label):
    found = [c for c in ax.collections if c.get_label() == label]
    assert len(found) == 1, [c.get_label() for c in ax.collections]
    return np.ma.filled(np.ma.asarray(found[0].get_array(), dtype=float), np.nan)


def _legend(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


# Pure helpers --------------------------------------------------------------------------------

def test_decode_categorical_from_the_cf_attributes():
    v = xr.DataArray(np.array([[0, 5], [3, 9]], np.int8), dims=("a", "b"),
                     attrs={"flag_values": [0, 3, 5], "flag_meanings": "x yy zzz"})
    assert sm.categories(v) == ("x", "yy", "zzz")
    assert sm.decode_categorical(v).tolist() == [["x", "zzz"], ["yy", ""]]
    masked = v.astype(float).where(v != 9)                   # a fill value masked to NaN
    masked.attrs = v.attrs
    assert sm.decode_categorical(masked).tolist() == [["x", "zzz"], ["yy", ""]]
    with pytest.raises(ValueError, match="flag_meanings"):
        sm.categories(xr.DataArray([0], dims="a", name="plain"))


def test_agreement_logic():
    pairs = {("synchronize", "anti-phase"): "agree", ("synchronize", "in-phase"): "agree",
             ("synchronize", "locked"): "agree", ("synchronize", "drifting"): "disagree",
             ("synchronize", "stopped"): "disagree", ("synchronize", "running"): "uncertain",
             ("no-synchronization", "drifting"): "agree", ("no-synchronization", "stopped"): "agree",
             ("no-synchronization", "anti-phase"): "disagree", ("no-synchronization", "locked"): "disagree",
             ("no-synchronization", "running"): "uncertain", ("uncertain", "locked"): "uncertain",
             ("uncertain", "drifting"): "uncertain", ("not-applicable", "stopped"): "uncertain",
             ("", "locked"): "", ("synchronize", ""): ""}
    verdicts, states = zip(*pairs)
    assert sm.agreement(verdicts, states).tolist() == list(pairs.values())


def test_most_common_breaks_ties_in_flag_order_and_ignores_missing():
    order = ("a", "b", "c")
    names = np.array([["b", "c", "c"], ["c", "b", ""], ["", "", ""], ["b", "a", "c"]])
    assert sm.most_common(names, order).tolist() == ["c", "b", "", "a"]
    assert sm.category_counts(names, order).tolist() == [[0, 1, 2], [0, 1, 1], [0, 0, 0], [1, 1, 1]]


def test_log_spacing_detection_and_cell_edges():
    assert sm.is_log_spaced(np.geomspace(0.1, 100, 4))
    assert sm.is_log_spaced([0.5, 1.0, 2.0])
    for linear in ([1, 2, 3, 4], [100, 101, 102], [0.1, 10], [-1, -2, -4], [0, 1, 2], [1, 1, 1]):
        assert not sm.is_log_spaced(linear), linear
    np.testing.assert_allclose(sm.cell_edges([1, 2, 4]), [0.5, 1.5, 3, 5])
    np.testing.assert_allclose(sm.cell_edges([1, 10, 100], log=True), [10 ** -0.5, 10 ** 0.5, 10 ** 1.5, 10 ** 2.5])
    np.testing.assert_allclose(sm.cell_edges([2.0]), [1.0, 3.0])


def test_axes_labels_units_factors_and_log():
    mass, damping = (sm.sweep_axis(sweep_2d(), d) for d in ("support.mass", "support.damping"))
    assert (mass.label, mass.log) == ("support.mass (kg)", True)
    assert (damping.label, damping.log) == ("support.damping (N s/m)", False)
    length = sm.sweep_axis(sweep_1d(), "clock.2.pendulum.length")
    assert length.label == "clock.2.pendulum.length (× base 0.25 m)"
    np.testing.assert_allclose(length.values, [0.98, 0.99, 1.0, 1.01, 1.02])
    assert sm.sweep_axes(sweep_2d()) == ("support.mass", "support.damping")


def test_sweep_map_data_decodes_the_store():
    ds = sweep_2d()
    meanings = STATES.split()
    data = sm.sweep_map_data(ds)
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
    assert data.agreement.tolist() == sm.agreement(data.verdict, data.state).tolist()
    one = sm.sweep_map_data(ds, start=1)
    assert one.start == 1 and one.start_label == "start 1 (90°)"
    assert one.state[0, 0] == meanings[states[0, 0, 1]]
    np.testing.assert_array_equal(one.codes("state")[0], [meanings.index(s) if s else np.nan for s in one.state[0]])
    with pytest.raises(ValueError, match="3 start"):
        sm.sweep_map_data(ds, start=3)


def test_sweep_map_data_sorts_the_axes():
    ds = sweep_2d().isel({"support.mass": [2, 0, 3, 1]})
    data, reference = sm.sweep_map_data(ds), sm.sweep_map_data(sweep_2d())
    np.testing.assert_allclose(data.axes[0].values, np.geomspace(0.1, 100.0, 4))
    assert data.verdict.tolist() == reference.verdict.tolist()
    assert data.done.tolist() == reference.done.tolist()


def test_basin_fractions():
    ds = sweep_2d()
    basins = sm.basin_fractions(ds)
    assert basins.states == tuple(STATES.split()) and basins.fractions.shape == (4, 3, 6)
    done = ds["done"].values
    np.testing.assert_allclose(basins.fractions[done].sum(axis=-1), 1.0)
    assert np.isnan(basins.fractions[~done]).all()
    states = ds["state"].values
    for k in range(6):
        np.testing.assert_allclose(basins.fractions[0, 0, k], np.mean(states[0, 0] == k))
    np.testing.assert_allclose(basins.fraction_most_common[done], basins.fractions[done].max(axis=-1))
    assert basins.most_common[1, 2] == "" and np.isnan(basins.fraction_most_common[1, 2])


# Figures -------------------------------------------------------------------------------------

def test_plot_sweep_2d_draws_the_data(fig):
    ds = sweep_2d()
    assert sm.plot_sweep(ds, fig=fig) is fig
    data = sm.sweep_map_data(ds)
    axes = fig.axes
    assert len(axes) == 3
    for ax, panel in zip(axes, sm.PANELS):
        np.testing.assert_array_equal(_mesh(ax, panel), data.codes(panel).T)
        assert ax.get_xlabel() == "support.mass (kg)" and ax.get_xscale() == "log"
        assert ax.get_yscale() == "linear"
        legend = _legend(ax)
        present = [c for c in data.categories(panel) if c in set(data.names(panel).ravel())]
        assert legend == present + ["not computed"]
        hatched = [c for c in ax.collections if c.get_label() == "not computed"]
        assert len(hatched) == 1 and hatched[0].get_hatch() and len(hatched[0].get_paths()) == 1
    assert axes[0].get_ylabel() == "support.damping (N s/m)"
    assert axes[0].get_shared_x_axes().joined(axes[0], axes[2])
    assert axes[0].get_shared_y_axes().joined(axes[0], axes[1])
    assert np.isnan(_mesh(axes[0], "verdict")[2, 1])      # the point not done
    assert set(_legend(axes[2])) <= {"agree", "disagree", "uncertain", "not computed"}


def test_plot_sweep_one_start(fig):
    sm.plot_sweep(sweep_2d(), fig=fig, start=2)
    data = sm.sweep_map_data(sweep_2d(), start=2)
    np.testing.assert_array_equal(_mesh(fig.axes[1], "state"), data.codes("state").T)
    assert "start 2 (180°)" in fig.axes[1].get_title()


def test_plot_sweep_1d_draws_strips_with_markers(fig):
    ds = sweep_1d()
    sm.plot_sweep(ds, fig=fig)
    data = sm.sweep_map_data(ds)
    axes = fig.axes
    assert len(axes) == 3
    for ax, panel in zip(axes, sm.PANELS):
        np.testing.assert_array_equal(_mesh(ax, panel), data.codes(panel)[None, :])
        (points,) = [c for c in ax.collections if c.get_label() == f"{panel} points"]
        np.testing.assert_allclose(points.get_offsets(), np.column_stack([data.axes[0].values, np.full(5, 0.5)]))
        expected = [to_rgba(sm.category_colour(n, data.categories(panel).index(n))) for n in data.names(panel)]
        np.testing.assert_allclose(points.get_facecolors(), expected)
        assert set(_legend(ax)) == set(data.names(panel).ravel()) - {""}
    assert axes[-1].get_xlabel() == "clock.2.pendulum.length (× base 0.25 m)"
    assert axes[0].get_xscale() == "linear"


def test_plot_sweep_new_figure_and_wrong_dimensions():
    ds = make_sweep({"a": ([1, 2], "kg"), "b": ([1, 2], "m"), "c": ([1, 2], "s")})
    with pytest.raises(ValueError, match="3 axes"):
        sm.plot_sweep(ds)
    figure = sm.plot_sweep(sweep_1d())
    try:
        assert len(figure.axes) == 3
    finally:
        plt.close(figure)


def test_plot_basins_1d_stacked_bars(ax):
    ds = make_sweep({"support.mass": (np.linspace(1, 5, 5), "kg")}, starts=(0, 45, 90, 135), seed=3,
                    not_done=[(3,)])
    assert sm.plot_basins(ds, ax=ax) is ax
    basins = sm.basin_fractions(ds)
    drawn = [c for c in ax.containers if c.get_label() != "not computed"]
    assert [c.get_label() for c in drawn] == [s for k, s in enumerate(basins.states)
                                             if np.nansum(basins.fractions[:, k]) > 0]
    total = np.zeros(5)
    for container in drawn:
        k = basins.states.index(container.get_label())
        heights = [p.get_height() for p in container.patches]
        np.testing.assert_allclose(heights, np.nan_to_num(basins.fractions[:, k]))
        np.testing.assert_allclose([p.get_y() for p in container.patches], total)
        total += heights
    np.testing.assert_allclose(total, [1, 1, 1, 0, 1])
    assert _legend(ax) == [c.get_label() for c in drawn] + ["not computed"]
    assert ax.get_xlabel() == "support.mass (kg)" and ax.get_ylabel() == "fraction of starts"


def test_plot_basins_2d_fraction_map(ax):
    ds = sweep_2d()
    sm.plot_basins(ds, ax=ax)
    basins = sm.basin_fractions(ds)
    np.testing.assert_allclose(_mesh(ax, "fraction in most common state"), basins.fraction_most_common.T)
    (points,) = [c for c in ax.collections if c.get_label() == "most common state"]
    shown = basins.done
    gx, gy = np.meshgrid(basins.axes[0].values, basins.axes[1].values, indexing="ij")
    np.testing.assert_allclose(points.get_offsets(), np.column_stack([gx[shown], gy[shown]]))
    best = basins.most_common[shown]
    np.testing.assert_allclose(points.get_facecolors(),
                               [to_rgba(sm.category_colour(s, basins.states.index(s))) for s in best])
    assert _legend(ax) == [s for s in basins.states if s in set(best)] + ["not computed"]
    assert ax.get_xscale() == "log" and ax.get_ylabel() == "support.damping (N s/m)"


@ZARR_V3_NOTE
@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_plot_sweep_file_from_a_zarr_store(tmp_path, suffix, magic):
    store = tmp_path / "s.zarr"
    sweep_2d().to_zarr(store)
    out = tmp_path / f"maps{suffix}"
    assert sm.plot_sweep_file(store, out) == out
    assert out.read_bytes().startswith(magic)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["s.zarr", out.name])   # no temporary left


@ZARR_V3_NOTE
def test_plot_sweep_file_1d_single_start(tmp_path):
    store = tmp_path / "one.zarr"
    sweep_1d().to_zarr(store)
    out = sm.plot_sweep_file(store, tmp_path / "one.PNG")
    assert out.read_bytes().startswith(b"\x89PNG")


def test_plot_sweep_file_rejects_other_suffixes(tmp_path):
    with pytest.raises(ValueError, match=r"\.png, \.svg, \.pdf"):
        sm.plot_sweep_file(tmp_path / "missing.zarr", tmp_path / "maps.jpg")
    assert list(tmp_path.iterdir()) == []


@ZARR_V3_NOTE
def test_zarr_round_trip_keeps_the_categories(tmp_path):
    store = tmp_path / "s.zarr"
    ds = sweep_2d()
    ds.to_zarr(store)
    with xr.open_zarr(store) as back:
        a, b = sm.sweep_map_data(back), sm.sweep_map_data(ds)
        assert a.verdict.tolist() == b.verdict.tolist() and a.state.tolist() == b.state.tolist()
        np.testing.assert_allclose(sm.basin_fractions(back).fractions, sm.basin_fractions(ds).fractions)


def test_code_minus_one_is_no_value_and_nan_start_is_the_system_start(fig):
    ds = make_sweep({"support.mass": (np.linspace(1, 4, 4), "kg"), "support.damping": ([1.0, 2.0], "N s/m")},
                    starts=(np.nan,))
    ds["verdict"][0, 1] = -1                     # the theory refused this point (it is done)
    data = sm.sweep_map_data(ds)
    assert data.verdict[0, 1] == "" and data.agreement[0, 1] == "" and data.done.all()
    assert data.start_label == "system start" and sm.sweep_map_data(ds, start=0).start_label == "system start"
    sm.plot_sweep(ds, fig=fig)
    assert _legend(fig.axes[0])[-1] == "no value" and "not computed" not in _legend(fig.axes[0])

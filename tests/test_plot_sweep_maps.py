"""Sweep maps (plot.sweep_maps): what is drawn is what the sweep store holds."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

from huygens_sync.plot import sweep_data as sd  # noqa: E402
from huygens_sync.plot import sweep_maps as sm  # noqa: E402

from sweep_stores import make_sweep, sweep_1d, sweep_2d, written_store  # noqa: E402


def _mesh(ax, label):
    found = [c for c in ax.collections if c.get_label() == label]
    assert len(found) == 1, [c.get_label() for c in ax.collections]
    return np.ma.filled(np.ma.asarray(found[0].get_array(), dtype=float), np.nan)


def _legend(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_plot_sweep_2d_draws_the_data(fig):
    ds = sweep_2d()
    assert sm.plot_sweep(ds, fig=fig) is fig
    data = sd.sweep_map_data(ds)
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
    data = sd.sweep_map_data(sweep_2d(), start=2)
    np.testing.assert_array_equal(_mesh(fig.axes[1], "state"), data.codes("state").T)
    assert "start 2 (180°)" in fig.axes[1].get_title()


def test_plot_sweep_1d_draws_strips_with_markers(fig):
    ds = sweep_1d()
    sm.plot_sweep(ds, fig=fig)
    data = sd.sweep_map_data(ds)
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
    basins = sd.basin_fractions(ds)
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
    basins = sd.basin_fractions(ds)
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


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_plot_sweep_file_from_a_zarr_store(tmp_path, suffix, magic):
    store = written_store(tmp_path / "s.zarr")
    out = tmp_path / f"maps{suffix}"
    assert sm.plot_sweep_file(store, out) == out
    assert out.read_bytes().startswith(magic)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["s.zarr", out.name])   # no temporary left


def test_plot_sweep_file_1d_single_start(tmp_path):
    store = written_store(tmp_path / "one.zarr", starts=None, two_d=False)
    out = sm.plot_sweep_file(store, tmp_path / "one.PNG")
    assert out.read_bytes().startswith(b"\x89PNG")


def test_plot_sweep_file_rejects_other_suffixes(tmp_path):
    with pytest.raises(ValueError, match=r"\.png, \.svg, \.pdf"):
        sm.plot_sweep_file(tmp_path / "missing.zarr", tmp_path / "maps.jpg")
    assert list(tmp_path.iterdir()) == []


def test_code_minus_one_is_no_value_and_nan_start_is_the_system_start(fig):
    ds = make_sweep({"support.mass": (np.linspace(1, 4, 4), "kg"), "support.damping": ([1.0, 2.0], "N s/m")},
                    starts=(np.nan,))
    ds["verdict"][0, 1] = -1                     # the theory refused this point (it is done)
    data = sd.sweep_map_data(ds)
    assert data.verdict[0, 1] == "" and data.agreement[0, 1] == "" and data.done.all()
    assert data.start_label == "system start" and sd.sweep_map_data(ds, start=0).start_label == "system start"
    sm.plot_sweep(ds, fig=fig)
    assert _legend(fig.axes[0])[-1] == "no value" and "not computed" not in _legend(fig.axes[0])


def test_log_axes_have_plain_number_ticks():
    """A geometrically spaced axis is drawn on a log scale whose tick labels are plain numbers
    (0.1, 1, 10, 100 and 2, 5 × 10^k), not powers like 6×10¹."""
    import matplotlib.pyplot as plt

    from huygens_sync.plot.sweep_maps import plot_sweep

    fig = plt.figure(figsize=(14, 5), layout="constrained")
    plot_sweep(sweep_2d(), fig=fig)
    fig.canvas.draw()
    ax = next(a for a in fig.axes if a.get_xscale() == "log")
    labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    assert labels and all("\\times" not in l and "^" not in l for l in labels)
    assert all(float(l.replace("\N{MINUS SIGN}", "-")) > 0 for l in labels)
    plt.close(fig)


def test_the_title_names_the_swept_parameter_paths(fig):
    from huygens_sync.plot.sweep_maps import plot_sweep

    plot_sweep(sweep_1d(), fig=fig)
    assert "sweep over clock.2.pendulum.length" in fig._suptitle.get_text()


def test_one_colour_means_one_thing_across_the_panels():
    """No two different categories of the verdict, state and agreement panels share a colour
    (green was 'synchronize' in one panel and 'agree' in the next)."""
    from matplotlib.colors import to_hex

    from huygens_sync.plot.sweep_data import AGREEMENT
    from huygens_sync.sweep import STATES, VERDICTS

    names = sorted(set(VERDICTS) | set(STATES) | set(AGREEMENT))
    colours = {name: to_hex(sm.category_colour(name)) for name in names}
    assert len(set(colours.values())) == len(names), colours
    assert to_hex(sm.NO_VALUE_COLOUR) not in colours.values()

"""The paper's Figs. 3-6 (plot.paper): what is drawn is what the analysis and simulation give."""

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import scipy.linalg  # noqa: E402

import huygens_sync as hs  # noqa: E402
from huygens_sync.analysis.constrained import halfway_direction  # noqa: E402
from huygens_sync.analysis.escapement import velocity_change_direction  # noqa: E402
from huygens_sync.plot import paper  # noqa: E402


@pytest.fixture(scope="module")
def sliding():
    return hs.analyze(hs.preset("sliding-pivot"))


@pytest.fixture(scope="module")
def run(sliding):
    return hs.simulate(sliding.system, periods=300, samples_per_period=2000, trajectory_periods=2)


@pytest.fixture
def ax():
    fig, ax = plt.subplots()
    yield ax
    plt.close(fig)


def _line(ax, start):
    found = [line for line in ax.lines if line.get_label().startswith(start)]
    assert len(found) == 1, [line.get_label() for line in ax.lines]
    return np.asarray(found[0].get_xydata())


def _draw(name, ax, sliding, run):
    return {"fig3": lambda: paper.fig3_limit_cycles(ax=ax),
            "fig4": lambda: paper.fig4_velocity_plane(sliding, ax=ax),
            "fig5": lambda: paper.fig5_damped_modes(sliding, ax=ax),
            "fig6": lambda: paper.fig6_steady_state(sliding, simulation=run, ax=ax)}[name]()


@pytest.mark.parametrize("name", ["fig3", "fig4", "fig5", "fig6"])
def test_draws_on_the_given_axes_with_units_and_a_legend(name, ax, sliding, run):
    assert _draw(name, ax, sliding, run) is ax
    for label in (ax.get_xlabel(), ax.get_ylabel()):
        assert " / " in label and ("v_P" in label or "x_A" in label), label
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(legend) >= 3 and all(legend)


def test_new_figure_when_no_axes_given():
    ax = paper.fig3_limit_cycles(sin_gammas=(0.05,), transient=False)
    assert ax is not None and len(ax.lines) == 1
    plt.close(ax.figure)


# --- Fig. 3 -------------------------------------------------------------------------------

def test_fig3_steady_cycle_is_eq6_to_8():
    pendulum = hs.preset("fixed-pivot").reference_pendulum
    for sin_gamma in (0.1, 0.005):
        ref, t, x, xdot = paper.limit_cycle_trajectory(pendulum, sin_gamma)
        assert ref.sin_gamma == pytest.approx(sin_gamma, rel=1e-12)
        v_p = ref.velocity_jump / -math.expm1(-math.pi * math.tan(math.asin(sin_gamma)))   # Eq. (8)
        assert np.abs(xdot).max() == pytest.approx(v_p, rel=1e-9)        # post-firing speed
        assert xdot[0] == pytest.approx(v_p, rel=1e-12) and xdot[-1] == pytest.approx(v_p, rel=1e-9)
        assert np.abs(x).max() == pytest.approx(ref.x_A, rel=1e-4)       # Eq. (9)
        # between firings: the exact damped free motion of Eq. (1)
        flow = np.array([[0.0, 1.0], [-ref.omega_n**2, -2 * ref.omega_decay]])
        first = t <= math.pi / ref.omega_nd
        exact = np.array([scipy.linalg.expm(flow * s) @ [0.0, v_p] for s in t[first][::40]])
        np.testing.assert_allclose(x[first][::40], exact[:, 0], rtol=0, atol=1e-9 * ref.x_A)
        np.testing.assert_allclose(xdot[first][::40], exact[:, 1], rtol=0, atol=1e-9 * v_p)
        # each firing: a vertical jump from ∓multiplier·v_P to ±v_P (Eq. 7)
        jumps = np.flatnonzero(np.diff(t) == 0)
        assert len(jumps) == 2
        np.testing.assert_allclose(np.abs(xdot[jumps]), ref.multiplier * v_p, rtol=1e-9)
        np.testing.assert_allclose(np.abs(xdot[jumps + 1]), v_p, rtol=1e-9)


def test_fig3_plots_the_cycles_in_v_p_units(ax):
    paper.fig3_limit_cycles(ax=ax)
    high, low = _line(ax, "limit cycle, sin γ = 0.1"), _line(ax, "limit cycle, sin γ = 0.005")
    assert np.abs(high[:, 1]).max() == pytest.approx(1.0, rel=1e-9)
    assert np.abs(low[:, 1]).max() == pytest.approx(1.0, rel=1e-9)
    assert np.abs(high[:, 1]).min() < 0.2                        # spirals in, then jumps out
    assert np.hypot(*low.T).min() > 0.98                        # nearly the unit circle
    assert [line.get_linestyle() for line in ax.lines] == ["-", "--", "--"]
    transient = _line(ax, "transient")
    assert transient[0, 1] == pytest.approx(paper.TRANSIENT_START)
    assert np.hypot(*transient.T).min() > 1.1                   # outside the limit cycle


# --- Fig. 4 -------------------------------------------------------------------------------

def test_fig4_arrows_are_the_modal_vectors(ax, sliding):
    paper.fig4_velocity_plane(sliding, ax=ax)
    x1, x2 = sliding.modes.vectors.T
    np.testing.assert_allclose(_line(ax, "modal vector x(1)")[1], x1, rtol=1e-12)
    np.testing.assert_allclose(_line(ax, "modal vector x(2)")[1], x2, rtol=1e-12)
    # Sec. 4.3: |x(2)| ≈ 1 > |x(1)|; y(2) small with the opposite sign
    assert abs(np.hypot(*x2) - 1) < 0.01 and np.hypot(*x2) > 3 * np.hypot(*x1)
    assert x2[1] < 0 < x2[0] and abs(x2[1]) < 0.1 * x2[0]
    corners = _line(ax, "bounding parallelogram")
    np.testing.assert_allclose(corners[0], (x1 + x2) / math.sqrt(2), rtol=1e-12)
    half = _line(ax, "half energy in each mode")
    np.testing.assert_allclose(half[0], corners[0], rtol=1e-12)       # starts at the upper-right corner
    np.testing.assert_allclose(_line(ax, "all energy in mode 2")[0], x2, rtol=1e-12)


def test_fig4_equal_energy_motions_have_equal_energy(sliding):
    tau, q, v = paper.equal_energy_motions(sliding)
    mass, _, stiffness, _ = sliding.assembled.dimensionless()
    energy = 0.5 * (np.einsum("csi,ij,csj->cs", v, mass, v) + np.einsum("csi,ij,csj->cs", q, stiffness, q))
    np.testing.assert_allclose(energy, 0.5, rtol=1e-12)
    np.testing.assert_allclose(q[:, 0], 0.0, atol=1e-15)


def test_fig4_change_in_velocity_vector(sliding):
    arrow = paper.velocity_change_arrow(sliding)
    mode = sliding.modes.vectors[:, 1]
    change = velocity_change_direction(sliding.assembled)
    assert abs(arrow @ mode) / np.hypot(*mode) == pytest.approx(np.hypot(*mode), rel=1e-12)
    assert arrow[0] * change[1] - arrow[1] * change[0] == pytest.approx(0.0, abs=1e-12)
    assert arrow @ change < 0                                       # a negative crossing


# --- Fig. 5 -------------------------------------------------------------------------------

def test_fig5_faster_decaying_mode_decays_at_its_damped_rate(sliding):
    tau, states = paper.damped_modal_motions(sliding)
    fast = int(np.argmax(sliding.damped.decay_ratios))
    rate = sliding.damped.decay_ratios[fast] * sliding.reference.sin_gamma      # ω_decay / ω_n
    assert tau[-1] == pytest.approx(5 / rate)
    n = sliding.assembled.size
    for component in (n, n + 1):
        z = states[fast, :, component]
        peaks = np.flatnonzero((z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:])) + 1
        slope = np.polyfit(tau[peaks], np.log(z[peaks]), 1)[0]
        assert -slope == pytest.approx(rate, rel=2e-3)
    mass, _, stiffness, _ = sliding.assembled.dimensionless()
    for z in states[:2, 0]:
        assert 0.5 * (z[n:] @ mass @ z[n:] + z[:n] @ stiffness @ z[:n]) == pytest.approx(0.5, rel=1e-12)
    np.testing.assert_allclose(states[2, 0], (states[0, 0] + states[1, 0]) / math.sqrt(2), rtol=1e-12)


def test_fig5_draws_the_motions_offset(ax, sliding):
    paper.fig5_damped_modes(sliding, ax=ax)
    tau, states = paper.damped_modal_motions(sliding)
    first = _line(ax, "all energy in damped mode 1")
    np.testing.assert_allclose(first[:, 0], states[0, :, 2], rtol=1e-12)
    offset = first[0, 1] - states[0, 0, 3]
    assert offset > 0
    np.testing.assert_allclose(first[:, 1] - offset, states[0, :, 3], rtol=1e-9, atol=1e-12)
    bottom = _line(ax, "half in each, last fifth")
    np.testing.assert_allclose(bottom[:, 1], states[2, tau >= 0.8 * tau[-1], 3], rtol=1e-12)


# --- Fig. 6 -------------------------------------------------------------------------------

def test_fig6_markers_are_the_constrained_velocities(ax, sliding, run):
    paper.fig6_steady_state(sliding, simulation=run, ax=ax)
    marks = np.array([line.get_xydata()[0] for line in ax.lines if line.get_marker() == "+"])
    mode = sliding.modes.vectors[:, 1]
    change = velocity_change_direction(sliding.assembled)
    expected = [sliding.constrained[1].velocity, sliding.constrain(change).velocity,
                sliding.constrain(halfway_direction(mode, change, sliding.assembled)).velocity]
    np.testing.assert_allclose(marks, [v * np.sign(v[0]) for v in expected], rtol=1e-12)
    assert marks[:, 0] == pytest.approx([0.44, 0.744, 0.577], abs=0.005)      # Sec. 4.6
    calculated = _line(ax, "calculated")
    np.testing.assert_array_equal(calculated, run.samples[:, 2:] / run.reference.v_P)
    assert calculated[:, 0].max() == pytest.approx(marks[0, 0], rel=0.05)      # matches the '+'
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert (x1 - x0) / (y1 - y0) == pytest.approx(32) and ax.get_aspect() == 32


def test_fig6_runs_the_simulation_it_plots(ax, sliding, run):
    paper.fig6_steady_state(sliding.system, ax=ax)
    np.testing.assert_array_equal(_line(ax, "calculated"), run.samples[:, 2:] / run.reference.v_P)


# --- other systems ---------------------------------------------------------------------------

def test_two_clocklike_modes_are_shown_on_the_pendulum_plane(ax):
    a = hs.analyze(hs.preset("table1-sluggish"))
    paper.fig4_velocity_plane(a, ax=ax)
    assert ax.get_xlabel().startswith("ẋ₁") and ax.get_ylabel().startswith("ẋ₂")
    np.testing.assert_allclose(_line(ax, "modal vector x(3)")[1], a.modes.vectors[:2, 2], rtol=1e-12)
    paper.fig4_velocity_plane(a, modes=(1, 2), coordinates=("x2", "y"), ax=ax)
    assert ax.get_ylabel().startswith("ẏ")


def test_bad_requests_are_refused():
    with pytest.raises(ValueError, match="two modes|two coordinates"):
        paper.fig4_velocity_plane(hs.preset("fixed-pivot"))
    with pytest.raises(ValueError, match="unknown coordinate 'z'"):
        paper.velocity_change_arrow(hs.analyze(hs.preset("sliding-pivot")), coordinates=("x1", "z"))
    with pytest.raises(ValueError, match="mode numbers"):
        paper.equal_energy_motions(hs.analyze(hs.preset("sliding-pivot")), modes=(1, 3))
    with pytest.raises(ValueError, match="sin_gamma"):
        paper.limit_cycle_trajectory(hs.preset("fixed-pivot").reference_pendulum, 1.5)


def test_firing_direction_follows_the_mode_pendulum_signs():
    a = hs.analyze(hs.preset("table1-identical"))
    kicks = [velocity_change_direction(a.assembled, c) for c in (0, 1)]
    signs = np.sign(a.modes.vectors[:2, :])
    for mode in (1, 2, 3):
        expected = sum(s * k for s, k in zip(signs[:, mode - 1], kicks) if s)
        np.testing.assert_allclose(paper.firing_direction(a, mode), expected, rtol=1e-12)


def test_fig3_legend_sits_off_the_curves(ax):
    """The legend is placed outside the axes (to their right), so it covers no curve."""
    paper.fig3_limit_cycles(ax=ax)
    ax.figure.canvas.draw()
    legend_box = ax.get_legend().get_window_extent()
    axes_box = ax.get_window_extent()
    assert legend_box.x0 >= axes_box.x1


def test_fig4_is_not_a_flat_strip_and_says_how_it_is_stretched(ax, sliding):
    """The ordinate is stretched by a round factor so the drawing is not squashed, and the label
    gives the factor; the ticks stay the true values (the data are not rescaled)."""
    paper.fig4_velocity_plane(sliding, ax=ax)
    stretch = ax.get_aspect()
    assert stretch in (1.0, 2.0, 5.0, 10.0, 20.0, 50.0)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert 0.4 <= stretch * (y1 - y0) / (x1 - x0) <= 1.5
    assert stretch == 1.0 or f"stretched ×{stretch:g}" in ax.get_ylabel()
    np.testing.assert_allclose(_line(ax, "modal vector x(1)")[1], sliding.modes.vectors[:, 0], rtol=1e-12)


def test_fig6_label_matches_its_stretch(ax, sliding, run):
    paper.fig6_steady_state(sliding, simulation=run, ax=ax)
    assert "stretched ×32" in ax.get_ylabel() and ax.get_aspect() == 32

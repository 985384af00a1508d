"""The paper's Figs. 3-6 for any system (Senator 2006, Secs. 3-4.6).

Each ``fig*`` function draws on ``ax`` (a new figure when None) and returns the Axes; what it
draws comes from the pure helpers beside it, which return arrays.  Units:

* Fig. 3: ω_n x / v_P and ẋ / v_P, each friction value scaled by its own limit cycle's
  post-firing speed v_P (Eq. 8), so the low-friction cycle is nearly the unit circle.
* Figs. 4-5: the *modified velocity plane* q̇ / (ω_n pend x_A), x_A of Eq. (9): lengths, like
  the unit-normalised modal vectors (x′M_x x = 1, Eq. 12).  A motion from zero displacement
  with velocity ω_n x_A x(k) has the energy ½ m(1+α)(ω_n x_A)²; time is τ = ω_n pend t.
* Fig. 6: velocities / v_P of the reference clock, like the constrained velocity components.

A system with more than two coordinates is shown projected on two (``coordinates``: default
the first pendulum and the support, or the first two pendulums when both modes shown are
clocklike); Figs. 4-5 show two of its modes (``modes``, 1-based: default the favoured
clocklike mode and the other mode that decays slowest, a free support's rigid-body mode only
if there is no other).  Every motion is computed in all coordinates and projected afterwards.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import scipy.linalg

from ..analysis.analyze import Analysis, analyze
from ..analysis.constrained import halfway_direction
from ..analysis.escapement import velocity_change_direction
from ..system.reference import reference_clock
from ..system.assemble import state_matrix
from ..system.params import STANDARD_GRAVITY, Pendulum, System

TRANSIENT_START = 1.25
"""Fig. 3's transient starts just after a firing at this multiple of v_P (outside the cycle)."""


def limit_cycle_trajectory(pendulum: Pendulum, sin_gamma: float, *, gravity: float = STANDARD_GRAVITY,
                           start: float = 1.0, half_cycles: float = 2.0, points: int = 400):
    """Exact fixed-pivot trajectory (Eqs. 6-7) of ``pendulum`` with sin γ_pend = ``sin_gamma``.

    The total friction is changed (f_air kept).  The motion starts just after a firing at x = 0
    with speed ``start`` · v_P; each half-cycle ends at a zero crossing, where Δv sign(ẋ⁻) is
    added (Eq. 7; a vertical segment).  ``start=1``, ``half_cycles=2`` is the closed limit cycle.

    Returns
    -------
    reference : ReferenceClock
        Of the changed pendulum: ω_n (rad/s), v_P (m/s, Eq. 8), x_A (m, Eq. 9), ….
    t, x, xdot : ndarray
        s, m, m/s; ``points`` samples per half-cycle.
    """
    if not 0.0 < sin_gamma < 1.0:
        raise ValueError(f"sin_gamma must lie in (0, 1), got {sin_gamma!r}")
    total = 2.0 * pendulum.mass * (1.0 + pendulum.alpha) * pendulum.natural_frequency(gravity) * sin_gamma
    f_air = pendulum.c_air / (pendulum.c_pivot + pendulum.c_air)
    ref = reference_clock(replace(pendulum, c_pivot=(1 - f_air) * total, c_air=f_air * total), gravity)
    half, v_plus, done, span, pieces = math.pi / ref.omega_nd, start * ref.v_P, 0.0, 0.0, []
    while done < half_cycles - 1e-12:
        span = min(1.0, half_cycles - done)
        tau = np.linspace(0.0, span * half, max(2, int(points * span) + 1))
        amplitude = v_plus / math.cos(ref.gamma) * np.exp(-ref.omega_decay * tau)
        x, xdot = amplitude / ref.omega_n * np.sin(ref.omega_nd * tau), amplitude * np.cos(ref.omega_nd * tau + ref.gamma)
        if span == 1.0:
            x[-1], xdot[-1] = 0.0, -v_plus * ref.multiplier      # exactly at the crossing (Eq. 6)
        pieces.append((done * half + tau, x, xdot))
        v_plus = -v_plus * ref.multiplier - math.copysign(ref.velocity_jump, v_plus)   # Eq. (7)
        done += span
    if span == 1.0:                                                     # the last firing's jump
        pieces.append((np.array([done * half]), np.zeros(1), np.array([v_plus])))
    t, x, xdot = (np.concatenate(column) for column in zip(*pieces))
    return ref, t, x, xdot


def fig3_limit_cycles(pendulum_or_system: Pendulum | System | None = None, *, sin_gammas=(0.1, 0.005),
                      transient: bool = True, half_cycles: float = 3.4, ax=None):
    """Fig. 3: fixed-pivot limit cycles (solid: first sin γ; dashed: the others) and a transient.

    ``pendulum_or_system``: the pendulum (a System's average pendulum; None: the
    ``fixed-pivot`` preset); in these units only sin γ changes the picture.  With
    ``transient``, also ``half_cycles`` half-cycles of the lowest-friction motion started
    just after a firing at ``TRANSIENT_START`` · v_P, outside its limit cycle.
    """
    if pendulum_or_system is None:
        from ..system.presets import preset
        pendulum_or_system = preset("fixed-pivot")
    system = isinstance(pendulum_or_system, System)
    pendulum = pendulum_or_system.reference_pendulum if system else pendulum_or_system
    gravity = pendulum_or_system.gravity if system else STANDARD_GRAVITY
    runs = [(s, 1.0, 2.0, "-" if n == 0 else "--", "k", f"limit cycle, sin γ = {s:g}")
            for n, s in enumerate(sin_gammas)]
    if transient:
        low = min(sin_gammas)
        runs.append((low, TRANSIENT_START, half_cycles, "--", "tab:red",
                     f"transient, sin γ = {low:g}, {half_cycles:g} half-cycles"))
    ax = _axes(ax)
    for sin_gamma, start, count, style, color, label in runs:
        ref, _, x, xdot = limit_cycle_trajectory(pendulum, sin_gamma, gravity=gravity, start=start,
                                                 half_cycles=count)
        ax.plot(ref.omega_n * x / ref.v_P, xdot / ref.v_P, style, color=color, lw=1.2, label=label)
    ax.set(xlabel="ω_n x / v_P  (v_P of each sin γ, Eq. 8)", ylabel="ẋ / v_P",
           title="Fig. 3: fixed-pivot clock limit cycles", aspect="equal")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small")   # off the curves
    return ax


def equal_energy_motions(analysis: Analysis, modes=None, *, points: int = 2000):
    """Fig. 4's equal-energy motions of the related dissipationless linear system (Sec. 4.3).

    Zero displacements and velocities x(a), x(b) (all energy in mode a, in mode b) and
    (x(a) + x(b))/√2 (half in each): energy ½ in units of m(1+α)(ω_n x_A)², over one period of
    the slower mode.  Returns τ = ω_n pend t, shape (s,), and displacements q / x_A and
    velocities q̇ / (ω_n x_A), shape (3, s, n), in every coordinate.
    """
    a, b = _modes(analysis, modes)
    omega = analysis.modes.frequency_ratios
    tau = np.linspace(0.0, 2.0 * math.pi / min((omega[k] for k in (a, b) if omega[k] > 0), default=1.0), points)
    starts = np.zeros((3, len(omega)))
    starts[0, a] = starts[1, b] = 1.0
    starts[2, [a, b]] = 1.0 / math.sqrt(2.0)
    phase = np.outer(tau, omega)
    w = starts[:, None, :] * tau[:, None] * np.sinc(phase / math.pi)     # sin(ωτ)/ω (τ when ω = 0)
    vectors = analysis.modes.vectors
    return tau, w @ vectors.T, (starts[:, None, :] * np.cos(phase)) @ vectors.T


def damped_modal_motions(analysis: Analysis, modes=None, *, points_per_period: int = 200,
                         max_points: int = 100_000):
    """Fig. 5's equal-initial-energy motions of the related damped linear system (Sec. 4.5).

    All initial energy in damped mode a, in damped mode b (the real part of each complex
    mode of the state matrix, phased for the largest initial velocity, so the displacement is
    nearly zero, signed like x(k), energy ½) and the sum of those two states / √2 (half in each).  Marched
    with ``scipy.linalg.expm`` of the state matrix over five time constants 5/ω_decay of the
    faster-decaying mode.  Returns τ = ω_n pend t, shape (s,), and states
    (q / x_A, q̇ / (ω_n x_A)), shape (3, s, 2n).
    """
    pair = _modes(analysis, modes)
    ref, n = analysis.reference, analysis.assembled.size
    scale = np.concatenate([np.ones(n), np.full(n, ref.omega_n)])
    A = state_matrix(analysis.assembled) * scale[None, :] / scale[:, None] / ref.omega_n
    eigenvalues, shapes = scipy.linalg.eig(A)
    mass, _, stiffness, _ = analysis.assembled.dimensionless()
    starts = []
    for k in pair:
        target = -analysis.damped.decay_ratios[k] * ref.sin_gamma + 1j * analysis.damped.frequency_ratios[k]
        psi = shapes[:, np.argmin(np.abs(eigenvalues - target))]
        re, im = psi.real[n:], psi.imag[n:]                  # Re(e^{iφ}ψ) = cos φ Re ψ − sin φ Im ψ
        cos, sin = np.linalg.eigh([[re @ mass @ re, -re @ mass @ im], [-re @ mass @ im, im @ mass @ im]])[1][:, -1]
        z = cos * psi.real - sin * psi.imag
        energy = 0.5 * (z[n:] @ mass @ z[n:] + z[:n] @ stiffness @ z[:n])
        if not energy > 0:
            raise ValueError(f"mode {k + 1} is the rigid-body mode of a frictionless support: "
                             f"it has no damped motion to draw")
        starts.append(z / math.sqrt(2.0 * energy) * (1.0 if analysis.modes.vectors[:, k] @ mass @ z[n:] >= 0 else -1.0))
    starts.append((starts[0] + starts[1]) / math.sqrt(2.0))
    end = 5.0 / (ref.sin_gamma * max(analysis.damped.decay_ratios[k] for k in pair))
    fast = max(analysis.damped.frequency_ratios[k] for k in pair) or 1.0
    tau = np.linspace(0.0, end, min(max_points, math.ceil(end * fast / (2 * math.pi) * points_per_period)) + 1)
    step = scipy.linalg.expm(A * tau[1])
    states = np.empty((len(tau), 2 * n, 3))
    states[0] = np.column_stack(starts)
    for i in range(1, len(tau)):
        states[i] = step @ states[i - 1]
    return tau, states.transpose(2, 0, 1)


def firing_direction(analysis: Analysis, mode: int) -> np.ndarray:
    """Δẋ / Δv = Σ_i sign(x(k)_i) M_x⁻¹ q_i: the escapements firing with the signs of mode k = ``mode``.

    For one clock M_x⁻¹ q (Sec. 4.4); for several, the summed firing pattern of that mode
    (Eq. 14; all pendulums cross zero together, as in the motion constrained along it).
    """
    signs = np.sign(analysis.modes.vectors[list(analysis.assembled.pendulum_index), mode - 1])
    signs[0] = signs[0] if signs.any() else 1.0
    return sum(s * velocity_change_direction(analysis.assembled, c) for c, s in enumerate(signs) if s)


def velocity_change_arrow(analysis: Analysis, coordinates=None, modes=None) -> np.ndarray:
    """Figs. 4-5's change-in-velocity vector in the plotted plane (units of ω_n x_A).

    −:func:`firing_direction` (a negative crossing, as in the paper) of the pair's clocklike mode
    that decays slowest, scaled so its projection on that modal vector is as long as the vector.
    """
    pair = _modes(analysis, modes)
    i, j = _pair(analysis, coordinates, pair)
    key = min(pair, key=lambda k: (not analysis.modes.clocklike[k], analysis.damped.decay_ratios[k]))
    mode, change = analysis.modes.vectors[[i, j], key], firing_direction(analysis, key + 1)[[i, j]]
    return -change * (mode @ mode) / abs(change @ mode)


def fig4_velocity_plane(system: System | Analysis, *, coordinates=None, modes=None, ax=None):
    """Fig. 4: the modified velocity plane of the related dissipationless linear system.

    Thick arrows: the normalised modal vectors x(a), x(b); dashed: the velocity projections of
    :func:`equal_energy_motions` (the modal ones lie on ±x(k); the half-and-half one starts at
    the upper-right corner (x(a) + x(b))/√2); grey: the bounding parallelogram
    (±x(a) ± x(b))/√2; thin arrow: :func:`velocity_change_arrow`.
    """
    analysis = _analysis(system)
    pair = _modes(analysis, modes)
    i, j = _pair(analysis, coordinates, pair)
    numbers = tuple(k + 1 for k in pair)
    _, _, velocity = equal_energy_motions(analysis, numbers)
    ax = _axes(ax)
    tips = [analysis.modes.vectors[[i, j], k] for k in pair]
    for c, (k, tip) in enumerate(zip(pair, tips)):
        kind = "clocklike" if analysis.modes.clocklike[k] else "non-clocklike"
        _arrow(ax, tip, f"C{c}", 2.5, f"modal vector x({k + 1}) ({kind})")
        ax.plot(velocity[c, :, i], velocity[c, :, j], "--", color=f"C{c}", lw=1, label=f"all energy in mode {k + 1}")
    ax.plot(velocity[2, :, i], velocity[2, :, j], "--", color="C2", lw=1, label="half energy in each mode")
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]]) @ np.array(tips) / math.sqrt(2.0)
    ax.plot(corners[:, 0], corners[:, 1], "-", color="0.6", lw=0.8, label="bounding parallelogram")
    _arrow(ax, velocity_change_arrow(analysis, (i, j), numbers), "k", 0.8, "Δẋ, negative crossing (scaled)")
    stretch = _stretch(corners[:, 0], corners[:, 1])
    _finish(ax, analysis, i, j, "(ω_n x_A)", "Fig. 4: modified velocity plane", aspect=stretch,
            note="" if stretch == 1 else f"  (axis stretched ×{stretch:g})")
    return ax


def fig5_damped_modes(system: System | Analysis, *, coordinates=None, modes=None, ax=None):
    """Fig. 5: equal-initial-energy damped modal motions, drawn offset vertically.

    Top to bottom: all initial energy in damped mode a; in damped mode b; half in each, over
    0 < τ < 5/ω_decay of the faster-decaying mode; half in each over the last fifth of that
    (with :func:`velocity_change_arrow`).  Each curve is centred on zero ordinate; the legend
    gives the offset added for display.
    """
    analysis = _analysis(system)
    pair = _modes(analysis, modes)
    i, j = _pair(analysis, coordinates, pair)
    numbers = tuple(k + 1 for k in pair)
    tau, states = damped_modal_motions(analysis, numbers)
    n = analysis.assembled.size
    last = tau >= 0.8 * tau[-1]
    curves = [(states[0], f"all energy in damped mode {numbers[0]}"), (states[1], f"all energy in damped mode {numbers[1]}"),
              (states[2], "half energy in each"), (states[2][last], "half in each, last fifth")]
    spacing = 2.4 * np.abs(states[:, :, n + j]).max()
    ax = _axes(ax)
    for row, (z, label) in enumerate(curves):
        offset = (3 - row) * spacing
        ax.plot(z[:, n + i], z[:, n + j] + offset, lw=0.8, color=f"C{row}",
                label=f"{label} (+{offset:.3g})" if offset else label)
    _arrow(ax, velocity_change_arrow(analysis, (i, j), numbers), "k", 0.8, "Δẋ, negative crossing (scaled)")
    _finish(ax, analysis, i, j, "(ω_n x_A)", f"Fig. 5: damped modal motions, 5/ω_decay = "
            f"{tau[-1] / (2 * math.pi):.3g} T_n pend", aspect="equal", note=", curves offset")
    return ax


def constrained_directions(analysis: Analysis, mode: int | None = None):
    """Fig. 6's constraints (Sec. 4.6): [(label, direction, constrained velocity / v_P)].

    Along the clocklike modal vector x(k) (1-based ``mode``, default the favoured one), along
    its :func:`firing_direction` Δẋ and half-way between.  Each velocity (peak components of
    the constrained limit cycle) is signed so the first pendulum's is ≥ 0.
    """
    k = (analysis.prediction.mode if mode is None else mode) - 1
    vector, change = analysis.modes.vectors[:, k], firing_direction(analysis, k + 1)
    out, first = [], analysis.assembled.pendulum_index[0]
    for label, d in ((f"along x({k + 1})", vector), ("along Δẋ", change),
                     ("half-way", halfway_direction(vector, change, analysis.assembled))):
        v = analysis.constrain(d).velocity
        if v is not None:
            out.append((label, d, v if v[first] >= 0 else -v))
    return out


def fig6_steady_state(system: System | Analysis, *, periods: float = 300, magnify: float = 32,
                      coordinates=None, shown_periods: float = 2.0, samples_per_period: float = 2000,
                      simulation=None, ax=None):
    """Fig. 6: the calculated steady state beside the constrained approximations (velocities / v_P).

    Solid: the last ``shown_periods`` periods of ``simulate(system, periods=periods, …)`` (or of
    the given ``simulation``'s samples); dashed: the trajectories of
    :func:`constrained_directions` (between ∓ their peak velocity), '+' at each steady
    pendulum velocity amplitude.  The ordinate is magnified: its range is 1/``magnify`` of the
    abscissa's, the aspect set to match (the paper's 1/32).
    """
    analysis = _analysis(system)
    i, j = _pair(analysis, coordinates)
    if simulation is None:
        from ..simulation.run import simulate
        simulation = simulate(analysis.system, periods=periods, samples_per_period=samples_per_period,
                              trajectory_periods=shown_periods)
    velocity = simulation.samples[:, analysis.assembled.size:] / simulation.reference.v_P
    ax = _axes(ax)
    ax.plot(velocity[:, i], velocity[:, j], "-", color="k", lw=1, label=f"calculated (last {shown_periods:g} periods)")
    reach = [np.abs(velocity[:, [i, j]]).max(axis=0)]
    for c, (label, _, v) in enumerate(constrained_directions(analysis)):
        tip = v[[i, j]]
        ax.plot([-tip[0], tip[0]], [-tip[1], tip[1]], "--", color=f"C{c}", lw=1, label=f"constrained {label}: {tip[0]:.3f}")
        ax.plot([tip[0]], [tip[1]], "+", color=f"C{c}", ms=14, mew=1.5)
        reach.append(np.abs(tip))
    reach = np.max(reach, axis=0)
    half = 1.08 * max(reach[0], magnify * reach[1])
    ax.set(xlim=(-half, half), ylim=(-half / magnify, half / magnify))
    _finish(ax, analysis, i, j, "v_P", "Fig. 6: calculated and constrained trajectories", aspect=magnify,
            note=f"  (axis stretched ×{magnify:g})", legend={"loc": "best"})
    return ax


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots()
    return ax


def _analysis(system) -> Analysis:
    return system if isinstance(system, Analysis) else analyze(system)


def _pair(analysis: Analysis, coordinates, modes=()) -> tuple[int, int]:
    """Indices of the two plotted coordinates (names or indices).

    Default: the first pendulum and the support (else the next coordinate); the first two
    pendulums when all 0-based ``modes`` are clocklike (the paper's (ẋ₁, ẋ₃) plane, Sec. 5.3).
    """
    names = analysis.coordinates
    if len(names) < 2:
        raise ValueError("this figure needs a system with at least two coordinates")
    if coordinates is None:
        pendulums = [names[k] for k in analysis.assembled.pendulum_index]
        if len(pendulums) > 1 and modes and all(analysis.modes.clocklike[k] for k in modes):
            coordinates = pendulums[:2]
        else:
            coordinates = (pendulums[0], "y" if "y" in names else next(c for c in names if c != pendulums[0]))
    for c in coordinates:
        if isinstance(c, str) and c not in names:
            raise ValueError(f"unknown coordinate {c!r}; this system has {', '.join(names)}")
    index = [names.index(c) if isinstance(c, str) else int(c) for c in coordinates]
    if len(index) != 2 or index[0] == index[1] or not all(0 <= k < len(names) for k in index):
        raise ValueError(f"coordinates must be two different coordinates of {', '.join(names)}")
    return index[0], index[1]


def _modes(analysis: Analysis, modes) -> tuple[int, int]:
    """0-based mode pair from 1-based ``modes``; default the favoured mode and its slowest rival."""
    count = analysis.assembled.size
    if count < 2:
        raise ValueError("this figure needs a system with at least two modes")
    if modes is None:
        favoured = analysis.prediction.mode - 1
        rival = min((k for k in range(count) if k != favoured),     # a rigid-body mode only if nothing else
                    key=lambda k: (analysis.modes.rigid_body[k], analysis.damped.decay_ratios[k]))
        return tuple(sorted((favoured, rival)))
    pair = tuple(int(k) - 1 for k in modes)
    if len(pair) != 2 or pair[0] == pair[1] or not all(0 <= k < count for k in pair):
        raise ValueError(f"modes must be two different mode numbers from 1 to {count}")
    return pair


def _finish(ax, analysis: Analysis, i: int, j: int, unit: str, title: str, *, aspect, note: str = "",
            legend=None) -> None:
    """Velocity axis labels (ẋ₁, ẏ, u̇₁ … / unit), title, aspect and legend."""
    dotted = [{"x": "ẋ", "y": "ẏ", "u": "u̇"}.get(name[0], name[0]) + name[1:].translate(_SUBSCRIPT)
              for name in (analysis.coordinates[i], analysis.coordinates[j])]
    ax.set(xlabel=f"{dotted[0]} / {unit}", ylabel=f"{dotted[1]} / {unit}{note}", title=title, aspect=aspect)
    ax.legend(**(legend or {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0)}), fontsize="small")


_SUBSCRIPT = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")

STRETCH_TARGET = 0.8
"""A velocity plane whose ordinate spans less than this fraction of its abscissa is drawn with
the ordinate stretched by a round factor, so that the figure is not a flat strip."""


def _stretch(x, y) -> float:
    """The round factor (1, 2 or 5 × 10ⁿ, at least 1) nearest to making y's span STRETCH_TARGET of x's."""
    ratio = STRETCH_TARGET * np.ptp(x) / max(np.ptp(y), 1e-300)
    if ratio <= 1.0:
        return 1.0
    decade = 10.0 ** math.floor(math.log10(ratio))
    return min((f * decade for f in (1.0, 2.0, 5.0, 10.0)), key=lambda f: abs(math.log(f / ratio)))


def _arrow(ax, tip, color, width, label) -> None:
    """A labelled line from the origin to ``tip`` with an arrowhead at the tip."""
    tip = np.asarray(tip, float)
    ax.plot([0.0, tip[0]], [0.0, tip[1]], "-", color=color, lw=width, label=label)
    ax.annotate("", xy=tuple(tip), xytext=tuple(0.85 * tip),
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": width, "shrinkA": 0, "shrinkB": 0})

"""Figures of locked states: bifurcation diagram, Floquet multipliers, basins, Arnold tongue.

Every function draws on the given ``ax`` (``fig`` for the bifurcation diagram; a new figure
when None) and returns it.  What is drawn comes from the pure helpers of :mod:`.orbit_data`;
the colours and line styles mean one thing in every panel: orbit / branch ``i`` has
:func:`.orbit_data.orbit_colour` ``(i)``, stable is solid and unstable dashed, and an event
kind has one marker (:data:`EVENT_MARKERS`).  Parameter axes are labelled with the path and
its SI units, and drawn on a log scale with plain-number ticks when the range spans more
than a decade.  matplotlib is imported only when a figure is drawn.
"""

from __future__ import annotations

import numpy as np

from ..orbits.continuation import EVENT_KINDS
from .orbit_data import (OUTCOME_COLOURS, basin_strip, bifurcation_data, neutral_mask, orbit_colour, orbit_label,
                         parameter_label, spans_decades, tongue_data)
from .ticks import readable_log_ticks

EVENT_MARKERS = {"fold": "o", "flip": "s", "neimark-sacker": "D", "branch-point": "^"}
STYLE = {True: "-", False: "--"}
"""Line style by stability."""

REFERENCE_COLOUR = "0.35"
"""The unit circle, ρ = 1 and zero detuning."""


def _axes(ax, size=(6.0, 4.0)):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=size, layout="constrained")
    return ax


def _parameter_axis(ax, which: str, values) -> None:
    """Plain-number tick labels (no offset); a log scale with ticks at 1, 2, 5 × 10^k when
    ``values`` span more than a decade."""
    from matplotlib.ticker import ScalarFormatter

    axis = ax.xaxis if which == "x" else ax.yaxis
    if not spans_decades(values):
        axis.set_major_formatter(ScalarFormatter(useOffset=False))
        return
    (ax.set_xscale if which == "x" else ax.set_yscale)("log")
    readable_log_ticks(axis)


def _stability_handles():
    from matplotlib.lines import Line2D

    return [Line2D([], [], color="0.3", ls=STYLE[s], label="stable" if s else "unstable") for s in (True, False)]


def plot_bifurcation(continuation, *, fig=None):
    """Bifurcation diagram: the locked states' phase differences and spectral radius against
    the continued parameter.

    One panel per clock k ≥ 2 (phase of clock k − clock 1, degrees, unwrapped along each
    branch: see :mod:`.orbit_data`), then the spectral radius ρ with the line ρ = 1.  Each
    branch has its colour, solid where stable and dashed where not (split where ρ crosses
    1); events are marked in every panel, one marker per kind.

    Parameters
    ----------
    continuation : Continuation
        From :func:`~huygens_sync.orbits.continue_orbit`.
    fig : Figure or SubFigure, optional
        Drawn on (its subplots are added); a new figure when None.

    Returns
    -------
    Figure or SubFigure
        ``fig``; its axes are the phase panels, then the spectral-radius panel.
    """
    drawings = bifurcation_data(continuation)
    others = max((d.segments[0].phases.shape[1] for d in drawings), default=1)
    if fig is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(8.0, 2.6 + 2.4 * others), layout="constrained")
    axes = fig.subplots(others + 1, 1, sharex=True)
    phase_axes, rho_ax = axes[:-1], axes[-1]
    for drawing in drawings:
        for segment in drawing.segments:
            for k, ax in enumerate(phase_axes):
                ax.plot(segment.values, segment.phases[:, k], color=drawing.colour, ls=STYLE[segment.stable],
                        lw=1.8, gid=f"branch {drawing.index + 1}")
            rho_ax.plot(segment.values, segment.spectral_radius, color=drawing.colour, ls=STYLE[segment.stable],
                        lw=1.5, gid=f"branch {drawing.index + 1}")
    events = [e for d in drawings for e in d.events]
    for kind in EVENT_KINDS:
        marks = [e for e in events if e.kind == kind]
        if not marks:
            continue
        style = dict(ls="none", marker=EVENT_MARKERS[kind], ms=7, mfc="white", mec="black", mew=1.3, zorder=4,
                     gid=f"event {kind}")
        for k, ax in enumerate(phase_axes):
            ax.plot([e.value for e in marks], [e.phases[k] for e in marks], label=kind, **style)
        rho_ax.plot([e.value for e in marks], [e.spectral_radius for e in marks], **style)
    rho_ax.axhline(1.0, color=REFERENCE_COLOUR, lw=0.9, ls=":", gid="rho = 1")
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    for k, ax in enumerate(phase_axes):
        ax.set_ylabel(f"phase, clock {k + 2} − clock 1 (deg)")
        ax.yaxis.set_major_locator(MaxNLocator(nbins=7, steps=[1, 1.5, 3, 4.5, 9, 10]))
        ax.grid(True, color="0.9", lw=0.6)
    rho_ax.set_ylabel("spectral radius ρ")
    rho_ax.grid(True, color="0.9", lw=0.6)
    rho_ax.set_xlabel(parameter_label(continuation.parameter))
    rho_ax.set_xlim(*sorted((continuation.start, continuation.to)))
    _parameter_axis(rho_ax, "x", (continuation.start, continuation.to))
    handles = [Line2D([], [], color=d.colour, lw=1.8, label=d.label) for d in drawings]
    handles += _stability_handles() + phase_axes[0].get_legend_handles_labels()[0]
    phase_axes[0].legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8,
                         borderaxespad=0.0)
    phase_axes[0].set_title(f"locked states along {continuation.parameter}", fontsize=10)
    return fig


def plot_multipliers(orbit_or_orbits, *, ax=None):
    """The non-trivial Floquet multipliers in the complex plane, with the unit circle.

    One colour per orbit (its label, stability and ρ in the legend); a free support's neutral
    multipliers (exactly 1, left out of ρ) are drawn as open stars.  Equal aspect.  Returns
    the Axes.
    """
    orbits = [orbit_or_orbits] if hasattr(orbit_or_orbits, "multipliers") else list(orbit_or_orbits)
    ax = _axes(ax, (5.2, 5.0))
    theta = np.linspace(0.0, 2.0 * np.pi, 721)
    ax.plot(np.cos(theta), np.sin(theta), color=REFERENCE_COLOUR, lw=0.9, gid="unit circle")
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.axvline(0.0, color="0.85", lw=0.6, zorder=0)
    any_neutral = False
    for k, orbit in enumerate(orbits):
        values, neutral = orbit.multipliers.values, neutral_mask(orbit.multipliers)
        ax.plot(values[~neutral].real, values[~neutral].imag, ls="none", marker="o", ms=6, color=orbit_colour(k),
                mec="black", mew=0.5, label=orbit_label(orbit), gid=f"orbit {k + 1}")
        if np.any(neutral):
            any_neutral = True
            ax.plot(values[neutral].real, values[neutral].imag, ls="none", marker="*", ms=14, mfc="none",
                    mec=orbit_colour(k), mew=1.2, gid=f"orbit {k + 1} neutral")
    handles = ax.get_legend_handles_labels()[0]
    if any_neutral:
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], ls="none", marker="*", ms=12, mfc="none", mec="0.3",
                              label="neutral (free support's symmetry)"))
    ax.set_aspect("equal", adjustable="box")
    reach = max([1.15] + [1.05 * float(np.abs(o.multipliers.values).max()) for o in orbits])
    ax.set(xlim=(-reach, reach), ylim=(-reach, reach), xlabel="Re μ", ylabel="Im μ",
           title="Floquet multipliers")
    ax.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.9)
    return ax


def plot_basins(census, *, ax=None):
    """Where random starts of two clocks end up, against clock 2's initial lag (deg, 0–360).

    One row per outcome (each stable state, then drifting, stopped, other; its basin
    fraction in the row label), each start a dot in its row, coloured by outcome.  Vertical
    lines mark every orbit of the census at the lag that starts on it (lag = −phase): solid
    for stable states, dashed for unstable ones (the basins' boundaries).  Returns the Axes.

    Raises
    ------
    ValueError
        If the census has no basins, or more than two clocks.
    """
    strip = basin_strip(census)
    ax = _axes(ax, (8.0, 1.6 + 0.45 * len(strip.row_outcomes)))
    colours = np.array(strip.row_colours, dtype=object)[strip.rows]
    ax.scatter(strip.lags_deg, strip.rows, c=list(colours), s=22, edgecolors="black", linewidths=0.4, zorder=3,
               gid="basin starts")
    for orbit in strip.orbits:
        at = [0.0, 360.0] if min(orbit.lag_deg, 360.0 - orbit.lag_deg) < 1e-6 else [orbit.lag_deg]
        for n, lag in enumerate(at):
            ax.axvline(lag, color=orbit_colour(orbit.index), ls=STYLE[orbit.stable], lw=1.4, zorder=2,
                       gid=f"orbit {orbit.index + 1}", label=f"{orbit.label} (lag {orbit.lag_deg:.1f}°)"
                       if n == 0 else "_")
    ax.set_yticks(range(len(strip.row_labels)), strip.row_labels)
    ax.set_ylim(len(strip.row_labels) - 0.5, -0.5)
    ax.set_xlim(-4.0, 364.0)               # lines at 0° and 360° clear of the frame
    ax.set_xticks(np.arange(0.0, 361.0, 45.0))
    ax.set_xlabel("initial lag of clock 2 behind clock 1 (deg)")
    ax.set_title(f"basins: {len(strip.lags_deg)} starts, {census.basins.periods:.0f} periods each", fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.3), ncols=2, fontsize=8, borderaxespad=0.0)
    return ax


def plot_tongue(tongue, *, ax=None):
    """An Arnold tongue: the locking range in relative detuning (value/base − 1, in %) against
    the coupling parameter, filled.

    Edges where a fold was found are solid lines with a marker at each fold; an edge with no
    fold within the searched span (locked all the way there) is drawn at the span's end,
    dotted, with an outward arrow and "beyond span"; a coupling value where no stable state
    was found is marked ×.  Returns the Axes.
    """
    data = tongue_data(tongue)
    ax = _axes(ax, (6.0, 4.5))
    from matplotlib.ticker import PercentFormatter

    locked = data.locked
    colour = orbit_colour(0)
    y = data.coupling
    ax.fill_betweenx(y, np.where(locked, data.lower, np.nan), np.where(locked, data.upper, np.nan),
                     color=colour, alpha=0.25, lw=0, label="locked", gid="locking range")
    ax.hlines(y[locked], data.lower[locked], data.upper[locked], color=colour, lw=0.8, gid="range at coupling")
    for edge, is_open, sign in ((data.lower, data.lower_open, -1.0), (data.upper, data.upper_open, 1.0)):
        found = locked & ~is_open
        ax.plot(np.where(locked, edge, np.nan), y, color=colour, lw=1.0, ls=":", gid="edge",
                label="no fold within the span" if sign < 0 and np.any(data.lower_open | data.upper_open) else "_")
        ax.plot(np.where(found, edge, np.nan), y, color=colour, lw=1.6, marker="o", ms=5, mec="black", mew=0.6,
                gid="fold", label="fold (edge of locking)" if sign < 0 else "_")
        for y0 in y[is_open]:
            ax.annotate("", xy=(sign * 1.45 * data.span, y0), xytext=(sign * data.span, y0),
                        arrowprops=dict(arrowstyle="->", color="0.3", lw=1.0), gid="open edge")
            ax.text(sign * 1.23 * data.span, y0, "beyond span", ha="center", va="bottom", fontsize=7,
                    color="0.3", gid="beyond span")
    if np.any(~locked):
        ax.plot(np.zeros(int(np.sum(~locked))), y[~locked], ls="none", marker="x", ms=8, color=OUTCOME_COLOURS["drifting"],
                gid="no stable state", label="no stable state")
    states = sorted({s for s in data.states if s})
    if len(states) > 1:                   # which state was followed, where it changes
        for x0, y0, state in zip(data.upper[locked], y[locked], np.array(data.states)[locked]):
            ax.annotate(state, (x0, y0), xytext=(6.0, 0.0), textcoords="offset points", va="center", fontsize=7,
                        color="0.3", gid="state")
    ax.axvline(0.0, color=REFERENCE_COLOUR, lw=0.8, ls="--", zorder=0)
    edges = np.abs(np.concatenate([data.lower[locked], data.upper[locked]]))
    reach = 1.5 * data.span if np.any(data.lower_open | data.upper_open) or not len(edges) else 1.25 * edges.max()
    ax.set_xlim(-reach, reach)
    ax.xaxis.set_major_formatter(PercentFormatter(1.0))
    _parameter_axis(ax, "y", y)
    if len(y) <= 8:                       # a few coupling values: tick each one
        from matplotlib.ticker import NullLocator

        ax.set_yticks(y, [f"{v:g}" for v in y])
        ax.yaxis.set_minor_locator(NullLocator())
    ax.set(xlabel=f"detuning of {tongue.detuning}, value/base − 1 (base {tongue.base:.6g})",
           ylabel=parameter_label(tongue.coupling),
           title=f"Arnold tongue of the {' / '.join(states) or 'locked'} state "
                 f"(searched ±{100.0 * data.span:.3g} %)")
    ax.title.set_fontsize(10)
    ax.legend(loc="best", fontsize=8)
    return ax

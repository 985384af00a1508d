"""What the figures of locked states show, as plain arrays (no matplotlib).

The drawing is in :mod:`.orbits`; these helpers turn a :class:`~huygens_sync.orbits.Continuation`,
a :class:`~huygens_sync.orbits.Census` or an :class:`~huygens_sync.orbits.ArnoldTongue` into
lines, segments and markers, so that what a figure shows can be checked against the data.

Conventions shared by every figure: orbit ``i`` of a census, branch ``i`` of a continuation
(which follows the census's orbits in order) and orbit ``i`` of a list have the colour
``orbit_colour(i)``; stable is solid, unstable dashed.  Phase differences along a branch are
unwrapped (no jump between +180° and −180°) and shifted by a multiple of 360° so that the middle
of the branch's range lies in (−90°, 270°]: anti-phase then sits at +180°, in-phase at 0°, and a
branch through ±180° stays one line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..simulation.diagnostics import wrap_degrees
from ..system.paths import SI_UNITS

ORBIT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#e377c2", "#17becf", "#bcbd22", "#8c8c00")
"""Colour of orbit / branch i (cycled); free of the red and brown that mean drifting and stopped."""

OUTCOME_COLOURS = {"drifting": "#d62728", "stopped": "#8c564b", "other": "0.55"}
"""Basin outcomes that are not a stable orbit (as the sweep maps colour drifting and stopped)."""

PHASE_MIDDLE_FROM = -90.0
"""A branch's displayed range has its middle in (this, this + 360] degrees."""

RETRACE_TOLERANCE = 5e-3
"""A branch within this of an earlier one (fractions of the parameter range and of 360°) is
the same curve, drawn once."""


def orbit_colour(index: int) -> str:
    return ORBIT_COLOURS[index % len(ORBIT_COLOURS)]


def parameter_label(path: str) -> str:
    """``"support.mass (kg)"``: the path and its SI units, by the path's last part."""
    units = "m/s²" if path == "gravity" else SI_UNITS.get(path.rsplit(".", 1)[-1])
    if units is None:
        return path
    return f"{path} ({units or 'dimensionless'})"


def spans_decades(values) -> bool:
    """Positive values whose largest is more than 10 × the smallest (drawn on a log axis)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return bool(len(v) and v.min() > 0.0 and v.max() > 10.0 * v.min())


def orbit_label(orbit) -> str:
    """``"anti-phase, stable, ρ = 0.96907"``."""
    return f"{orbit.label}, {'stable' if orbit.stable else 'unstable'}, ρ = {orbit.spectral_radius:.5f}"


def neutral_mask(multipliers) -> np.ndarray:
    """Which of ``multipliers.values`` are a free support's neutral symmetries."""
    return ~np.isin(multipliers.values, multipliers.others)


# Bifurcation diagram ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Segment:
    """A run of points of one stability: parameter values (SI), phase differences (deg, shape
    (points, N − 1), as displayed) and spectral radius.  Neighbouring segments share the point
    where ρ crosses 1 (interpolated linearly)."""

    stable: bool
    values: np.ndarray
    phases: np.ndarray
    spectral_radius: np.ndarray


@dataclass(frozen=True)
class EventMark:
    """A bifurcation event where it is drawn: kind, value (SI), phases (deg, as displayed), ρ."""

    kind: str
    value: float
    phases: np.ndarray
    spectral_radius: float


@dataclass(frozen=True)
class BranchDrawing:
    """Branch ``index`` of a continuation as drawn: its label, segments and events."""

    index: int
    label: str
    segments: tuple[Segment, ...]
    events: tuple[EventMark, ...]

    @property
    def colour(self) -> str:
        return orbit_colour(self.index)


def displayed_phases(phases) -> np.ndarray:
    """Phase differences along a branch (deg, shape (points, N − 1)), unwrapped along it and
    shifted by 360° per column so the middle of its range lies in (−90°, 270°]."""
    unwrapped = np.degrees(np.unwrap(np.radians(np.atleast_2d(np.asarray(phases, dtype=float))), axis=0))
    middle = 0.5 * (unwrapped.min(axis=0) + unwrapped.max(axis=0))
    turns = np.ceil((middle - PHASE_MIDDLE_FROM) / 360.0) - 1.0
    return unwrapped - 360.0 * turns


def stability_segments(values, phases, spectral_radius) -> tuple[Segment, ...]:
    """Split a branch into runs of one stability (ρ < 1 or not).  Each run gets, at either
    end where the stability changes, the point where ρ crosses 1 (interpolated linearly)."""
    arrays = (np.asarray(values, float), np.asarray(phases, float), np.asarray(spectral_radius, float))
    rho = arrays[2]
    stable = rho < 1.0
    bounds = [0, *(np.flatnonzero(stable[1:] != stable[:-1]) + 1).tolist(), len(rho)]

    def crossing(a, k):                 # where ρ = 1 between points k − 1 and k
        w = (1.0 - rho[k - 1]) / (rho[k] - rho[k - 1])
        return np.asarray(a[k - 1] + w * (a[k] - a[k - 1]))[None]

    segments = []
    for start, stop in zip(bounds[:-1], bounds[1:]):
        parts = []
        for a in arrays:
            pieces = [crossing(a, start)] if start > 0 else []
            pieces.append(a[start:stop])
            if stop < len(rho):
                pieces.append(crossing(a, stop))
            parts.append(np.concatenate(pieces))
        segments.append(Segment(bool(stable[start]), *parts))
    return tuple(segments)


def _event_mark(event, values, phases, span) -> EventMark:
    """The event with its phases shifted by 360° onto the branch's displayed line (the point
    nearest in value and phase)."""
    raw = np.asarray(event.orbit.phase_difference_deg, dtype=float)
    distance = np.abs(values - event.value) / span + np.abs(wrap_degrees(phases - raw)).sum(axis=1) / 360.0
    near = phases[int(np.argmin(distance))]
    return EventMark(event.kind, float(event.value), near + wrap_degrees(raw - near), float(event.orbit.spectral_radius))


def bifurcation_data(continuation) -> tuple[BranchDrawing, ...]:
    """Every branch of ``continuation`` as drawn by :func:`.orbits.plot_bifurcation`.

    A branch that retraces an earlier one (the same curve followed from another of its states,
    as from the two states that meet at a fold) is left out, and named in the earlier branch's
    label: one whose middle half of points lies within :data:`RETRACE_TOLERANCE` of the earlier
    branch's line (the ends may overhang it by a step)."""
    span = abs(continuation.to - continuation.start) or 1.0
    drawn: list[tuple[int, np.ndarray, np.ndarray]] = []         # (branch index, values, phases)
    retraced: dict[int, list[int]] = {}
    for index, branch in enumerate(continuation.branches):
        if not branch.points:
            continue
        values = branch.values
        phases = displayed_phases([p.orbit.phase_difference_deg for p in branch.points])
        earlier = next((k for k, v, p in drawn if _retraces(values, phases, v, p, span)), None)
        if earlier is None:
            drawn.append((index, values, phases))
            retraced[index] = []
        else:
            retraced[earlier].append(index)
    drawings = []
    for index, values, phases in drawn:
        branch = continuation.branches[index]
        start = branch.points[0].orbit
        rho = np.array([p.orbit.spectral_radius for p in branch.points])
        names = "".join(f" = {k + 1}" for k in retraced[index])
        label = f"branch {index + 1}{names}: {start.label} ({'stable' if start.stable else 'unstable'} at start)"
        drawings.append(BranchDrawing(index, label, stability_segments(values, phases, rho),
                                      tuple(_event_mark(e, values, phases, span) for e in branch.events)))
    return tuple(drawings)


def _retraces(values, phases, line_values, line_phases, span) -> bool:
    """The middle half of the points (values, phases) lies within RETRACE_TOLERANCE of the
    polyline through (line_values, line_phases), in units of ``span`` and of 360° (phases
    compared mod 360°)."""
    quarter = len(values) // 4
    middle = slice(quarter, len(values) - quarter)
    points = np.column_stack([values[middle] / span, phases[middle] / 360.0])
    line = np.column_stack([line_values / span, line_phases / 360.0])
    start, direction = line[:-1], np.diff(line, axis=0)
    if len(direction) == 0:
        start, direction = line, np.zeros_like(line)
    offset = points[:, None, :] - start[None, :, :]
    offset[..., 1:] = wrap_degrees(360.0 * offset[..., 1:]) / 360.0
    length = np.einsum("sj,sj->s", direction, direction)
    along = np.clip(np.divide(np.einsum("psj,sj->ps", offset, direction), length,
                              out=np.zeros(offset.shape[:2]), where=length > 0), 0.0, 1.0)
    distance = np.linalg.norm(offset - along[..., None] * direction[None], axis=2).min(axis=1)
    return bool(np.all(distance <= RETRACE_TOLERANCE))


# Basins -------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class OrbitLag:
    """An orbit as an initial lag (deg in [0, 360)): clock 2 this far behind clock 1 starts on it."""

    index: int
    lag_deg: float
    stable: bool
    label: str


@dataclass(frozen=True)
class BasinStrip:
    """Basin starts as drawn: each start's lag (deg, [0, 360)) and row; the rows' outcomes
    (``orbit <i>`` or one of the census's other outcomes), labels and colours; the orbits."""

    lags_deg: np.ndarray
    rows: np.ndarray
    row_outcomes: tuple[str, ...]
    row_labels: tuple[str, ...]
    row_colours: tuple[str, ...]
    orbits: tuple[OrbitLag, ...]


def basin_strip(census) -> BasinStrip:
    """The basin starts of a two-clock census by outcome: one row per stable orbit (even one
    no start reached), then one per other outcome that occurred.

    Raises
    ------
    ValueError
        For a census without basins or with more than two clocks.
    """
    basins = census.basins
    if basins is None:
        raise ValueError("this census has no basins: compute them with "
                         "locked_states(system, basins=K), K seeded starts simulated to the end")
    if basins.start_lags_deg.shape[1] != 1:
        raise ValueError(f"plot_basins draws two clocks (one initial lag); this census has "
                         f"{basins.start_lags_deg.shape[1] + 1}: use census.basins.fraction('orbit <i>') "
                         "for each state's basin fraction, or plot census.basins.start_lags_deg by outcome")
    outcomes = [f"orbit {k}" for k, o in enumerate(census.orbits) if o.stable]
    outcomes += [name for name in OUTCOME_COLOURS if name in basins.outcome]
    outcomes += sorted(set(basins.outcome) - set(outcomes))
    labels, colours = [], []
    for name in outcomes:
        share = f"{100.0 * basins.fraction(name):.0f} %"
        if name.startswith("orbit "):
            k = int(name.split()[1])
            labels.append(f"{census.orbits[k].label} ({share})")
            colours.append(orbit_colour(k))
        else:
            labels.append(f"{name} ({share})")
            colours.append(OUTCOME_COLOURS.get(name, "0.55"))
    orbits = tuple(OrbitLag(k, float(np.mod(-o.phase_difference_deg[0], 360.0)), o.stable, orbit_label(o))
                   for k, o in enumerate(census.orbits))
    return BasinStrip(lags_deg=np.mod(basins.start_lags_deg[:, 0], 360.0),
                      rows=np.array([outcomes.index(o) for o in basins.outcome]),
                      row_outcomes=tuple(outcomes), row_labels=tuple(labels), row_colours=tuple(colours),
                      orbits=orbits)


# Arnold tongue ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TongueData:
    """An Arnold tongue as drawn, sorted by coupling: relative detuning (value/base − 1) of the
    lower and upper edges, with NaN (no fold within the span) replaced by ∓span and flagged
    ``open``; ``locked`` False where no stable state was found (both edges NaN there)."""

    coupling: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    lower_open: np.ndarray
    upper_open: np.ndarray
    locked: np.ndarray
    states: tuple[str, ...]
    span: float


def tongue_data(tongue) -> TongueData:
    order = np.argsort(tongue.coupling_values, kind="stable")
    locked = np.array([bool(tongue.state[k]) for k in order])

    def edge(values, sign):
        relative = np.asarray(values, dtype=float)[order] / tongue.base - 1.0
        is_open = ~np.isfinite(relative) & locked
        return np.where(is_open, sign * tongue.span, relative), is_open

    (lower, lower_open), (upper, upper_open) = edge(tongue.lower, -1.0), edge(tongue.upper, 1.0)
    return TongueData(np.asarray(tongue.coupling_values, dtype=float)[order], lower, upper, lower_open, upper_open,
                      locked, tuple(tongue.state[k] for k in order), float(tongue.span))

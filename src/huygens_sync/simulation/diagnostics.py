"""What a simulated run did: per-clock rates and amplitudes, phases, lock and its kind.

Everything is computed from the records alone (:class:`CrossingRecord`, :class:`PeakRecord`).
A clock's phase advances by π at each of its zero crossings (0 mod 2π at a crossing with
positive velocity, π at a negative one); phase differences are measured at the crossings of
clock k against clock 1's phase, linearly interpolated between its crossings.  Steady-state
quantities are taken over a final window, ``[t_end − window_fraction·(t_end − t_start), t_end]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..system.reference import ReferenceClock
from ..vocabulary import SyncState, phase_state
from .record import CrossingRecord, PeakRecord

SECONDS_PER_DAY = 86400.0


@dataclass(frozen=True)
class LockTolerances:
    """When clocks count as locked, and in which state.

    Attributes
    ----------
    phase_deg : float
        Each phase difference must stay within ± this of its window mean, degrees: over the
        window its peak-to-peak variation is at most ``2·phase_deg``.  Default 5°.
    frequency : float
        Largest relative spread (max − min)/mean of the clocks' window frequencies in lock,
        dimensionless.  Default 1e-4.
    state_deg : float
        A locked pair with |Δφ| within this of 180° is anti-phase; locked clocks with every
        |Δφ| within this of 0° are in-phase, degrees.  Default 20°.
    """

    phase_deg: float = 5.0
    frequency: float = 1e-4
    state_deg: float = 20.0


def _json_float(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


@dataclass(frozen=True)
class ClockDiagnostics:
    """One clock over the run.

    Attributes
    ----------
    coordinate : str
        Name of the clock's pendulum coordinate.
    firings : int
        Escapement firings over the run (fired crossings with t_start ≤ t ≤ t_end).
    frequency_ratio : float
        ω/ω_n over the window, ω = π·(n − 1)/(t_last − t_first) from its n crossings there
        (rad/s over rad/s); nan with fewer than 2 crossings in the window.
    peak_speed_ratio : float
        Mean post-firing speed of its fired crossings in the window over v_P; nan if none.
    amplitude_ratio : float
        Mean |x| at its turning points in the window over x_A; nan if no peaks there.
    stopped : bool
        No fired crossing, or fewer than 2 crossings, in the window.
    stopped_time : float or None
        If stopped: time of the first non-fired crossing after its last firing, or the last
        firing's time if it has no later crossing, or t_start if it never fired, s.
    """

    coordinate: str
    firings: int
    frequency_ratio: float
    peak_speed_ratio: float
    amplitude_ratio: float
    stopped: bool
    stopped_time: float | None

    def to_dict(self) -> dict:
        """JSON-ready dict (nan → None)."""
        return {"coordinate": self.coordinate, "firings": int(self.firings),
                "frequency_ratio": _json_float(self.frequency_ratio),
                "peak_speed_ratio": _json_float(self.peak_speed_ratio),
                "amplitude_ratio": _json_float(self.amplitude_ratio),
                "stopped": bool(self.stopped), "stopped_time": _json_float(self.stopped_time)}


@dataclass(frozen=True)
class SyncDiagnostics:
    """The clocks together.

    Attributes
    ----------
    state : SyncState
        ``anti-phase``, ``in-phase``, ``locked`` (in lock, neither), ``drifting`` or
        ``stopped`` (any clock stopped); a single clock is ``running`` or ``stopped``.
        ``too-short`` if the diagnostic window is shorter than one reference period, where
        a running clock need not cross zero twice: then no clock counts as stopped.
    locked : bool
        Whether the clocks are phase- and frequency-locked over the window (False for one clock).
    phase_difference_deg : tuple of float
        Clocks 2..N minus clock 1, mean over the window wrapped into (−180, 180], degrees;
        nan where no sample falls in the window.
    lock_time : float or None
        Earliest phase-difference sample time from which every phase difference stays within
        ± phase_deg of its window mean to the end, s; None if not locked.
    rate_seconds_per_day : float or None
        (ω_sync/ω_nd − 1)·86400, s/day, ω_sync the mean of the clocks' window frequencies:
        positive = the clocks gain on the uncoupled reference clock.  None if any clock stopped.
    """

    state: str
    locked: bool
    phase_difference_deg: tuple[float, ...]
    lock_time: float | None
    rate_seconds_per_day: float | None

    def to_dict(self, period: float) -> dict:
        """JSON-ready dict; ``lock_time_periods`` is lock_time/``period`` (period in s)."""
        return {"state": self.state, "locked": bool(self.locked),
                "phase_difference_deg": [_json_float(d) for d in self.phase_difference_deg],
                "lock_time_periods": None if self.lock_time is None else float(self.lock_time / period),
                "rate_seconds_per_day": _json_float(self.rate_seconds_per_day)}


@dataclass(frozen=True)
class Diagnostics:
    """Per-clock and joint diagnostics, and the window (t0, t1) they use, s."""

    clocks: tuple[ClockDiagnostics, ...]
    sync: SyncDiagnostics
    window: tuple[float, float]

    def to_dict(self, period: float) -> dict:
        """JSON-ready dict: ``clocks``, ``sync`` (see :meth:`SyncDiagnostics.to_dict`), ``window``."""
        return {"clocks": [c.to_dict() for c in self.clocks], "sync": self.sync.to_dict(period),
                "window": [float(self.window[0]), float(self.window[1])]}


def wrap_degrees(values) -> np.ndarray:
    """Angles in degrees wrapped into (−180, 180] (congruent mod 360)."""
    wrapped = 180.0 - np.mod(180.0 - np.asarray(values, dtype=float), 360.0)
    return np.where(wrapped <= -180.0, wrapped + 360.0, wrapped)


def _phase_of(crossings: CrossingRecord) -> tuple[np.ndarray, np.ndarray]:
    """One clock's crossing times (in time order, as every record is) and phases there."""
    times = np.asarray(crossings.time, dtype=float)
    if len(times) == 0:
        return times, np.empty(0)
    start = 0.0 if crossings.direction[0] > 0 else math.pi
    return times, start + math.pi * np.arange(len(times))


def clock_phases(crossings: CrossingRecord, n_clocks: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per clock, its crossing times (s) and unwrapped phase there (rad).

    Each crossing advances the phase by π; it is 0 (mod 2π) at the clock's first crossing if
    that has direction +1, π if −1.
    """
    return [_phase_of(crossings.of_clock(k)) for k in range(n_clocks)]


def phase_difference(crossings: CrossingRecord, clock: int, *,
                     reference_clock: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Phase of ``clock`` minus phase of ``reference_clock`` at the crossings of ``clock``.

    The reference phase is linearly interpolated between its crossings; times outside its
    crossing span are dropped.  Returns (times in s, difference in degrees, unwrapped:
    continuous along the run, defined up to one multiple of 360°; wrap with :func:`wrap_degrees`).
    """
    return _phase_difference(crossings.of_clock(clock), crossings.of_clock(reference_clock))


def _phase_difference(own: CrossingRecord, reference: CrossingRecord) -> tuple[np.ndarray, np.ndarray]:
    times, phase = _phase_of(own)
    ref_times, ref_phase = _phase_of(reference)
    if len(ref_times) == 0:
        return np.empty(0), np.empty(0)
    keep = _between(times, ref_times[0], ref_times[-1])
    times = times[keep]
    return times, np.degrees(phase[keep] - np.interp(times, ref_times, ref_phase))


def _mean_or_nan(values: np.ndarray) -> float:
    return float(values.sum()) / len(values) if len(values) else math.nan


def _between(times: np.ndarray, t0: float, t1: float) -> slice:
    """The records with t0 ≤ t ≤ t1, as a slice (``times`` sorted)."""
    return slice(int(np.searchsorted(times, t0, "left")), int(np.searchsorted(times, t1, "right")))


def _clock(own: CrossingRecord, peaks: PeakRecord, k: int, coordinate: str, t_start: float,
           window: tuple[float, float], reference: ReferenceClock) -> tuple[ClockDiagnostics, float]:
    t0, t1 = window
    in_run, in_window = _between(own.time, t_start, t1), _between(own.time, t0, t1)
    times = own.time[in_window]
    span = float(times[-1] - times[0]) if len(times) >= 2 else 0.0
    omega = math.pi * (len(times) - 1) / span if span > 0 else math.nan
    fired_in_window = own.fired[in_window]
    stopped = len(times) < 2 or not fired_in_window.any()
    stopped_time = None
    if stopped:
        run_times, run_fired = own.time[in_run], own.fired[in_run]
        fired_times = run_times[run_fired]
        if len(fired_times) == 0:
            stopped_time = float(t_start)
        else:
            last = fired_times[-1]
            later = run_times[(run_times > last) & ~run_fired]
            stopped_time = float(later[0] if len(later) else last)
    turns = peaks.value[(peaks.clock == k) & (peaks.time >= t0) & (peaks.time <= t1)] if len(peaks) else peaks.value
    diag = ClockDiagnostics(
        coordinate=coordinate, firings=int(np.count_nonzero(own.fired[in_run])),
        frequency_ratio=omega / reference.omega_n,
        peak_speed_ratio=_mean_or_nan(own.speed_after[in_window][fired_in_window]) / reference.v_P,
        amplitude_ratio=_mean_or_nan(np.abs(turns)) / reference.x_A,
        stopped=stopped, stopped_time=stopped_time)
    return diag, omega


def diagnose(crossings: CrossingRecord, peaks: PeakRecord, *, coordinates: tuple[str, ...],
             t_start: float, t_end: float, reference: ReferenceClock, window_fraction: float = 0.1,
             tolerances: LockTolerances = LockTolerances()) -> Diagnostics:
    """Diagnose a run of ``len(coordinates)`` clocks from its records.

    Parameters
    ----------
    crossings, peaks : CrossingRecord, PeakRecord
        The run's records (clock indices 0-based, in the order of ``coordinates``).
    coordinates : tuple of str
        The pendulum coordinate names, one per clock.
    t_start, t_end : float
        The run's span, s.
    reference : ReferenceClock
        The uncoupled clock whose ω_n, ω_nd, v_P and x_A scale the results.
    window_fraction : float
        Final fraction of the run over which steady-state quantities are taken (0, 1].
    tolerances : LockTolerances
        What counts as locked, in-phase, anti-phase.
    """
    if not coordinates:
        raise ValueError("diagnose needs at least one clock")
    if not t_end > t_start:
        raise ValueError(f"t_end ({t_end}) must exceed t_start ({t_start})")
    if not 0.0 < window_fraction <= 1.0:
        raise ValueError(f"window_fraction must be in (0, 1], got {window_fraction}")
    window = (t_end - window_fraction * (t_end - t_start), float(t_end))
    per_clock = [crossings.of_clock(k) for k in range(len(coordinates))]
    results = [_clock(per_clock[k], peaks, k, name, t_start, window, reference)
               for k, name in enumerate(coordinates)]
    clocks = tuple(r[0] for r in results)
    if window[1] - window[0] < reference.period:
        unjudged = tuple(replace(c, stopped=False, stopped_time=None) for c in clocks)
        no_phases = (math.nan,) * (len(clocks) - 1)
        return Diagnostics(unjudged, SyncDiagnostics(SyncState.TOO_SHORT, False, no_phases, None, None), window)
    omegas = [r[1] for r in results]                # a few floats: plain Python is quickest
    mean_omega = sum(omegas) / len(omegas)
    any_stopped = any(c.stopped for c in clocks)
    rate = None if any_stopped else (mean_omega / reference.omega_nd - 1.0) * SECONDS_PER_DAY
    if len(clocks) == 1:
        state = SyncState.STOPPED if any_stopped else SyncState.RUNNING
        return Diagnostics(clocks, SyncDiagnostics(state, False, (), None, rate), window)

    series = [_phase_difference(per_clock[k], per_clock[0]) for k in range(1, len(clocks))]
    until_end = [_between(t, -math.inf, window[1]) for t, _ in series]
    series = [(t[keep], d[keep]) for (t, d), keep in zip(series, until_end)]
    in_window = [d[_between(t, window[0], math.inf)] for t, d in series]
    means = [_mean_or_nan(d) for d in in_window]
    phase_ok = all(len(d) and d.max() - d.min() <= 2.0 * tolerances.phase_deg for d in in_window)
    frequency_ok = (not any_stopped and all(map(math.isfinite, omegas))
                    and max(omegas) - min(omegas) <= tolerances.frequency * abs(mean_omega))
    locked = bool(not any_stopped and phase_ok and frequency_ok)
    wrapped = tuple(float(wrap_degrees(m)) if math.isfinite(m) else math.nan for m in means)

    lock_time = None
    if locked:
        last_bad = -math.inf
        for (t, d), m in zip(series, means):
            bad = np.abs(d - m) > tolerances.phase_deg
            if bad.any():
                last_bad = max(last_bad, float(t[bad][-1]))
        after = [t[np.searchsorted(t, last_bad, "right")] for t, _ in series if t[-1] > last_bad]
        lock_time = min(map(float, after)) if after else last_bad  # the last sample was out of band

    if any_stopped:
        state = SyncState.STOPPED
    elif not locked:
        state = SyncState.DRIFTING
    else:
        state = phase_state(wrapped, tolerances.state_deg)
    return Diagnostics(clocks, SyncDiagnostics(state, locked, wrapped, lock_time, rate), window)

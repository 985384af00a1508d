"""Partial synchrony of N clocks: locked pairs, clusters, and the Kuramoto order parameter.

With three or more clocks "locked or not" is too coarse: two clocks may hold anti-phase while
a third slips past them.  From the firing record alone (each crossing advances a clock's
phase by π, as in :mod:`.diagnostics`):

* every **pair** (i, j) is locked when, over the final window, their phase difference stays
  within ± ``phase_deg`` of its mean and their frequencies agree to ``frequency`` relative;
  its slip rate is the drift of the unwrapped difference, in cycles per day;
* **clusters** are the groups of mutually locked clocks (connected components of the locked
  pairs), each with its phase pattern and common frequency;
* the **order parameter** r(t) = |(1/N) Σ_k e^{iθ_k(t)}| (Kuramoto), with each clock's phase
  interpolated linearly between its crossings: 1 when all swing together, about 1/√N for
  incoherent phases.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..vocabulary import SyncState, phase_state
from .diagnostics import SECONDS_PER_DAY, LockTolerances, _phase_difference, _phase_of, wrap_degrees
from .record import CrossingRecord


@dataclass(frozen=True)
class PairSync:
    """Clocks ``first`` < ``second`` (1-based) over the window."""

    first: int
    second: int
    locked: bool
    phase_difference_deg: float | None
    spread_deg: float
    slip_cycles_per_day: float

    def to_dict(self) -> dict:
        return {"clocks": [self.first, self.second], "locked": self.locked,
                "phase_difference_deg": self.phase_difference_deg, "spread_deg": _finite(self.spread_deg),
                "slip_cycles_per_day": _finite(self.slip_cycles_per_day)}


@dataclass(frozen=True)
class Cluster:
    """Mutually locked clocks (1-based), their phases against the first of them and their pattern."""

    clocks: tuple[int, ...]
    phase_difference_deg: tuple[float, ...]
    frequency_ratio: float
    pattern: str

    def to_dict(self) -> dict:
        return {"clocks": list(self.clocks), "phase_difference_deg": list(self.phase_difference_deg),
                "frequency_ratio": _finite(self.frequency_ratio), "pattern": self.pattern}


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def order_parameter(crossings: CrossingRecord, n_clocks: int, times: np.ndarray) -> np.ndarray:
    """r(t) at ``times`` (s); NaN where some clock has no phase yet (before its first crossing
    or after its last)."""
    times = np.asarray(times, dtype=float)
    total = np.zeros(len(times), dtype=complex)
    valid = np.ones(len(times), dtype=bool)
    for k in range(n_clocks):
        crossing_times, phase = _phase_of(crossings.of_clock(k))
        if len(crossing_times) < 2:
            return np.full(len(times), np.nan)
        valid &= (times >= crossing_times[0]) & (times <= crossing_times[-1])
        total += np.exp(1j * np.interp(times, crossing_times, phase))
    r = np.abs(total) / n_clocks
    r[~valid] = np.nan
    return r


def pair_sync(crossings: CrossingRecord, first: int, second: int, window: tuple[float, float],
              omegas: list[float], tolerances: LockTolerances = LockTolerances()) -> PairSync:
    """The pair (``first``, ``second``), 0-based, over ``window`` (s); ``omegas`` the clocks'
    window frequencies (rad/s)."""
    times, difference = _phase_difference(crossings.of_clock(second), crossings.of_clock(first))
    keep = (times >= window[0]) & (times <= window[1])
    times, difference = times[keep], difference[keep]
    if len(difference) < 2:
        return PairSync(first + 1, second + 1, False, None, math.nan, math.nan)
    spread = float(difference.max() - difference.min())
    slip = float((difference[-1] - difference[0]) / 360.0 / (times[-1] - times[0]) * SECONDS_PER_DAY)
    pair = (omegas[first], omegas[second])
    frequency_ok = all(map(math.isfinite, pair)) and abs(pair[0] - pair[1]) <= tolerances.frequency * abs(sum(pair) / 2)
    locked = bool(spread <= 2.0 * tolerances.phase_deg and frequency_ok)
    mean = float(wrap_degrees(difference.mean())) if locked else None
    return PairSync(first + 1, second + 1, locked, mean, spread, slip)


def clusters(pairs: list[PairSync], n_clocks: int, omegas: list[float], omega_n: float,
             tolerances: LockTolerances = LockTolerances()) -> tuple[tuple[Cluster, ...], tuple[int, ...]]:
    """Clusters of two or more mutually locked clocks, and the clocks outside every cluster (1-based)."""
    parent = list(range(n_clocks))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for pair in pairs:
        if pair.locked:
            parent[root(pair.first - 1)] = root(pair.second - 1)
    groups: dict[int, list[int]] = {}
    for k in range(n_clocks):
        groups.setdefault(root(k), []).append(k)
    by_pair = {(p.first, p.second): p for p in pairs}
    found, outside = [], []
    for members in groups.values():
        if len(members) == 1:
            outside.append(members[0] + 1)
            continue
        lead = members[0]
        phases = tuple(_phase_against(by_pair, lead + 1, k + 1) for k in members[1:])
        omega = sum(omegas[k] for k in members) / len(members)
        found.append(Cluster(tuple(k + 1 for k in members), phases, omega / omega_n,
                             pattern(phases, tolerances.state_deg)))
    return tuple(sorted(found, key=lambda c: c.clocks)), tuple(sorted(outside))


def _phase_against(by_pair: dict, lead: int, other: int) -> float:
    pair = by_pair.get((lead, other))
    if pair is not None and pair.phase_difference_deg is not None:
        return pair.phase_difference_deg
    pair = by_pair[(other, lead)] if (other, lead) in by_pair else None
    if pair is not None and pair.phase_difference_deg is not None:
        return float(wrap_degrees(-pair.phase_difference_deg))
    return math.nan      # locked only through other clocks of the cluster


def pattern(phases_deg: tuple[float, ...], state_deg: float) -> str:
    """``in-phase``, ``anti-phase`` (a pair at 180°), ``splay`` (N phases evenly spaced round the
    circle) or ``locked``, for phases against the cluster's first clock (deg)."""
    phases = [p for p in phases_deg if math.isfinite(p)]
    if len(phases) != len(phases_deg):
        return SyncState.LOCKED
    state = phase_state(phases, state_deg)
    if state != SyncState.LOCKED:
        return state
    count = len(phases) + 1
    if count >= 3:
        ordered = np.sort(np.mod([0.0, *phases], 360.0))
        gaps = np.diff(np.append(ordered, ordered[0] + 360.0))
        if np.all(np.abs(gaps - 360.0 / count) <= state_deg):
            return "splay"
    return "locked"


@dataclass(frozen=True)
class Synchrony:
    """Every pair, the clusters, the clocks outside them and the order parameter's window mean."""

    pairs: tuple[PairSync, ...]
    clusters: tuple[Cluster, ...]
    outside: tuple[int, ...]
    order_parameter: float

    def to_dict(self) -> dict:
        return {"pairs": [p.to_dict() for p in self.pairs], "clusters": [c.to_dict() for c in self.clusters],
                "outside": list(self.outside), "order_parameter": _finite(self.order_parameter)}


SAMPLES_PER_PERIOD = 8
"""The order parameter's window mean samples r(t) this many times a reference period."""


def partial_synchrony(crossings: CrossingRecord, n_clocks: int, window: tuple[float, float],
                      frequency_ratios: list[float], omega_n: float, period: float,
                      tolerances: LockTolerances = LockTolerances()) -> Synchrony:
    """The partial synchrony of a run over its diagnostic ``window`` (s): ``frequency_ratios``
    are the clocks' window frequencies over ``omega_n`` (rad/s), ``period`` the reference
    period (s) that sets the order parameter's sampling."""
    omegas = [r * omega_n for r in frequency_ratios]
    pairs = [pair_sync(crossings, i, j, window, omegas, tolerances)
             for i in range(n_clocks) for j in range(i + 1, n_clocks)]
    found, outside = clusters(pairs, n_clocks, omegas, omega_n, tolerances)
    count = max(2, int((window[1] - window[0]) / period * SAMPLES_PER_PERIOD))
    r = order_parameter(crossings, n_clocks, np.linspace(window[0], window[1], count))
    mean = float(np.nanmean(r)) if np.any(np.isfinite(r)) else math.nan
    return Synchrony(tuple(pairs), found, outside, mean)

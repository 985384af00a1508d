"""The check the paper could not make: its predictions beside exact simulations.

Senator (Sec. 7.2) could not simulate two clocks with non-simultaneous firings and had to
predict from related systems.  Here every table case (and the one-clock sliding pivot of
Fig. 6) is simulated exactly from two stated starts, both on the reference limit cycle:

* ``near in-phase``: clock 2 is 18° ahead of clock 1;
* ``near anti-phase``: clock 2 is 198° ahead (180° + 18°).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..analysis.analyze import analyze
from ..simulation.ensemble import simulate_ensemble
from ..simulation.run import Simulation
from ..simulation.start import phase_start
from ..system.presets import preset
from ..vocabulary import EXPECTED_STATE, SYNCHRONIZED, Agreement, agreement

CASES = ("sliding-pivot", "table1-identical", "table1-sluggish", "table2-identical",
         "table2-sluggish", "table3-identical", "table3-sluggish")

STARTS = {"near in-phase": 18.0, "near anti-phase": 198.0}
"""Start name → phase of clock 2 ahead of clock 1, degrees (Sec. 7.2-style starts)."""

PERIODS = 3000.0
"""Reference periods per run: every table case settles well within this."""


@dataclass(frozen=True)
class TheoryVsSimulation:
    """One case and start: what the theory predicted and what the exact simulation did.

    Speeds are post-firing pendulum speeds in units of v_P; the predicted ones are those of
    the constrained system along the predicted mode (Sec. 4.6).
    """

    case: str
    start: str
    verdict: str
    predicted_mode: int | None
    predicted_phase: str
    predicted_speeds: tuple[float, ...] | None
    state: str
    phase_difference_deg: float | None
    lock_time_periods: float | None
    speeds: tuple[float, ...]
    rate_seconds_per_day: float | None
    run: Simulation | None = field(default=None, repr=False, compare=False)
    """The simulation itself (its trajectory sampled over ``trajectory_periods``)."""

    @property
    def agrees(self) -> bool | None:
        """Whether the simulation did what the verdict said, by :func:`.vocabulary.agreement`;
        None where that rule is uncertain.  The phase is compared separately: see
        :attr:`phase_as_predicted`."""
        return {Agreement.AGREE: True, Agreement.DISAGREE: False}.get(agreement(self.verdict, self.state))

    @property
    def phase_as_predicted(self) -> bool | None:
        """For a lock: whether it is in the predicted mode's pendulum phase pattern."""
        expected = EXPECTED_STATE.get(self.predicted_phase)
        if expected is None or self.state not in SYNCHRONIZED:
            return None
        return self.state == expected


def theory_vs_simulation(*, periods: float = PERIODS, workers: int | None = None,
                         cases: tuple[str, ...] = CASES,
                         trajectory_periods: float = 0.0) -> list[TheoryVsSimulation]:
    """Analyze and simulate every case from every start (one start for a single clock).

    ``trajectory_periods``: how much of each run's end to keep sampled in ``row.run`` (20
    samples per period), for plots; default none.
    """
    jobs = []
    analyses = {}
    for name in cases:
        analysis = analyses[name] = analyze(preset(name))
        starts = STARTS if analysis.system.n_clocks == 2 else {"limit cycle": None}
        for start, phase in starts.items():
            z0 = phase_start(analysis.assembled, analysis.reference,
                             [0.0, phase] if phase is not None else [0.0])
            jobs.append((name, analysis.system, start, z0))
    runs = simulate_ensemble([j[1] for j in jobs], initials=[j[3] for j in jobs], periods=periods,
                             workers=workers, trajectory_periods=trajectory_periods)
    rows = []
    for (name, system, start, _), run in zip(jobs, runs):
        analysis = analyses[name]
        prediction = analysis.prediction
        mode = prediction.mode
        speeds = analysis.constrained[mode - 1].pendulum_speeds(analysis.assembled) if mode else None
        sync = run.diagnostics.sync
        rows.append(TheoryVsSimulation(
            case=name, start=start, verdict=prediction.verdict, predicted_mode=mode,
            predicted_phase=prediction.pendulum_phase,
            predicted_speeds=None if speeds is None else tuple(float(s) for s in speeds),
            state=sync.state,
            phase_difference_deg=sync.phase_difference_deg[0] if sync.phase_difference_deg else None,
            lock_time_periods=None if sync.lock_time is None else sync.lock_time / run.reference.period,
            speeds=tuple(c.peak_speed_ratio for c in run.diagnostics.clocks),
            rate_seconds_per_day=sync.rate_seconds_per_day, run=run))
    return rows


def as_table(rows: list[TheoryVsSimulation]) -> tuple[list[str], list[list[str]]]:
    """Header and text cells, shared by the terminal table, the report and its CSV."""
    speeds = lambda values: "n/a" if values is None else " / ".join(f"{v:.3f}" for v in values)
    optional = lambda value, fmt: "n/a" if value is None else format(value, fmt)
    answer = {True: "yes", False: "NO", None: "-"}
    header = ["case", "start", "predicted", "mode", "constr. speeds", "simulated", "Δφ °",
              "lock (T)", "steady speeds", "s/day", "verdict ok", "phase ok"]
    cells = [[r.case, r.start, r.verdict, f"{r.predicted_mode} ({r.predicted_phase})",
              speeds(r.predicted_speeds), r.state, optional(r.phase_difference_deg, "+.1f"),
              optional(r.lock_time_periods, ".0f"), speeds(r.speeds), optional(r.rate_seconds_per_day, "+.1f"),
              answer[r.agrees], answer[r.phase_as_predicted]] for r in rows]
    return header, cells


def as_records(rows: list[TheoryVsSimulation]) -> tuple[list[str], list[list]]:
    """Header and cells for the CSV: numbers in numeric columns (one per clock for speeds),
    empty where there is no value, and true/false for the agreement checks."""
    clocks = max((len(r.speeds) for r in rows), default=0)
    header = ["case", "start", "predicted", "predicted_mode", "predicted_phase",
              *[f"constrained_speed_{k}" for k in range(1, clocks + 1)], "simulated", "phase_difference_deg",
              "lock_time_periods", *[f"steady_speed_{k}" for k in range(1, clocks + 1)],
              "rate_seconds_per_day", "verdict_agrees", "phase_as_predicted"]
    blank = lambda value: "" if value is None else value
    padded = lambda values: [blank(v) for v in (list(values or ()) + [None] * clocks)[:clocks]]
    flag = {True: "true", False: "false", None: ""}
    cells = [[r.case, r.start, r.verdict, blank(r.predicted_mode), r.predicted_phase, *padded(r.predicted_speeds),
              r.state, blank(r.phase_difference_deg), blank(r.lock_time_periods), *padded(r.speeds),
              blank(r.rate_seconds_per_day), flag[r.agrees], flag[r.phase_as_predicted]] for r in rows]
    return header, cells

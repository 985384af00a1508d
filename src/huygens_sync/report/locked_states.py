"""The report's "Locked states" section: every synchronized state of every paper case, exactly.

For each two-clock case of Tables 1-3 the census (:func:`locked_states`) lists all locked
states with their Floquet stability and basin fractions; beside them stand the theory's
verdict and what the exact simulations from the report's two starts did.  The bifurcation
diagram follows table1-identical's in-phase and anti-phase states as the support mass grows
from Table 1's to Table 3's (×14, Sec. 7.1).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..analysis.analyze import analyze
from ..orbits.census import Census, locked_states
from ..orbits.continuation import Continuation, continue_orbit
from ..system.presets import preset
from .theory_vs_simulation import TheoryVsSimulation

CASES = ("table1-identical", "table1-sluggish", "table2-identical", "table2-sluggish",
         "table3-identical", "table3-sluggish")

MASS_FACTOR = 14.0
"""Table 3's support mass over Table 1's (Sec. 7.1)."""


@dataclass(frozen=True)
class CaseStates:
    """One case: its census, the theory's verdict and favoured phase, and the simulated runs."""

    case: str
    census: Census
    verdict: str
    predicted_phase: str
    simulated: tuple[TheoryVsSimulation, ...]


def case_states(rows: list[TheoryVsSimulation] | tuple = (), *, starts: int = 24,
                basins: int = 24, cases: tuple[str, ...] = CASES) -> list[CaseStates]:
    """The census of every case (``basins`` seeded starts each), beside the theory and ``rows``."""
    result = []
    for case in cases:
        system = preset(case)
        prediction = analyze(system).prediction
        result.append(CaseStates(case=case, census=locked_states(system, starts=starts, basins=basins),
                                 verdict=prediction.verdict, predicted_phase=prediction.pendulum_phase,
                                 simulated=tuple(r for r in rows if r.case == case)))
    return result


def table1_mass_continuation(*, steps: int = 80) -> Continuation:
    """table1-identical's locked states followed as the support mass grows ×14."""
    system = preset("table1-identical")
    return continue_orbit(system, "support.mass", MASS_FACTOR * system.support.mass, steps=steps)


def as_table(states: list[CaseStates]) -> tuple[list[str], list[list[str]]]:
    """Header and text cells: one row per locked state."""
    header = ["case", "state", "Δφ °", "ω/ω_n", "ρ", "stable", "e-fold (T)", "lock est. (T)", "basin",
              "predicted", "simulated"]
    cells = []
    for entry in states:
        simulated = "; ".join(f"{r.start}: {r.state}"
                              + ("" if r.lock_time_periods is None else f" after {r.lock_time_periods:.0f} T")
                              for r in entry.simulated) or "-"
        predicted = f"{entry.verdict} ({entry.predicted_phase})"
        if not entry.census.orbits:
            cells.append([entry.case, "none found", "-", "-", "-", "-", "-", "-", "-", predicted, simulated])
            continue
        for k, orbit in enumerate(entry.census.orbits):
            fraction = entry.census.basin_fraction(k)
            lock = orbit.lock_time_periods
            cells.append([entry.case, orbit.label, " / ".join(f"{d:+.1f}" for d in orbit.phase_difference_deg),
                          f"{orbit.frequency_ratio:.6f}", f"{orbit.spectral_radius:.5f}",
                          "yes" if orbit.stable else "no", f"{orbit.efolding_periods:.0f}",
                          "-" if lock is None else f"{lock:.0f}",
                          "-" if fraction is None else f"{fraction:.2f}", predicted, simulated])
            predicted = simulated = ""           # once per case
    return header, cells


def as_records(states: list[CaseStates]) -> tuple[list[str], list[list]]:
    """Header and cells for the CSV: one row per locked state (a row with empty values for a
    case with none), numbers in numeric columns."""
    clocks = max((s.census.system.n_clocks for s in states), default=2)
    header = ["case", "state", *[f"phase_difference_deg_{k}" for k in range(2, clocks + 1)], "frequency_ratio",
              "period_s", "spectral_radius", "stable", "efolding_periods", "lock_time_periods", "basin_fraction",
              "rate_seconds_per_day", "predicted", "predicted_phase"]
    cells = []
    for entry in states:
        if not entry.census.orbits:
            cells.append([entry.case, "none found", *[""] * (len(header) - 4), entry.verdict, entry.predicted_phase])
        for k, orbit in enumerate(entry.census.orbits):
            fraction, lock = entry.census.basin_fraction(k), orbit.lock_time_periods
            phases = list(orbit.phase_difference_deg) + [""] * (clocks - 1 - len(orbit.phase_difference_deg))
            cells.append([entry.case, orbit.label, *phases, orbit.frequency_ratio, orbit.period_s,
                          orbit.spectral_radius, "true" if orbit.stable else "false", orbit.efolding_periods,
                          "" if lock is None else lock, "" if fraction is None else fraction,
                          orbit.rate_seconds_per_day, entry.verdict, entry.predicted_phase])
    return header, cells

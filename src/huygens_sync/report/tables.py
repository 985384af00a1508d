"""Tables 1-3 and the figures quoted in the text, recomputed beside the printed values.

Every entry is recomputed from its preset through the general assembler and compared with
the printed value to the printed precision: within half a unit of the last printed digit.
A symmetry value (``0``, ``1`` or ``1.0`` printed beside values with more decimals) is
checked to the finest precision of its group; a figure the text gives as "about" is checked
to one unit of its last digit.  Entries
that the paper prints wrongly are marked with their erratum, not hidden.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Callable

import numpy as np

from ..analysis.analyze import Analysis, analyze
from ..analysis.escapement import velocity_change_direction
from ..system.presets import preset
from .paper_values import ERRATA, TABLES


@dataclass(frozen=True)
class Comparison:
    """One printed number beside its recomputation.

    Attributes
    ----------
    source : str
        ``Table 1`` … or ``Sec. 6.4``.
    case : str
        The preset it is computed from.
    item : str
        What it is, e.g. ``vector mode 3 [y]``.
    printed : str
        As printed.
    computed : float
    tolerance : float
        Half a unit of the printed precision.
    erratum : str or None
        Why the printed value is wrong, where it is.
    """

    source: str
    case: str
    item: str
    printed: str
    computed: float
    tolerance: float
    erratum: str | None = None

    @property
    def difference(self) -> float:
        return self.computed - float(self.printed)

    @property
    def matches(self) -> bool:
        return abs(self.difference) <= self.tolerance

    @property
    def status(self) -> str:
        if self.erratum is not None:
            return "erratum"
        return "ok" if self.matches else "MISS"


@cache
def analysis_of(name: str) -> Analysis:
    """The analysis of preset ``name`` (cached: every table entry of a case uses it)."""
    return analyze(preset(name))


def table_comparisons() -> list[Comparison]:
    """Every recoverable entry of Tables 1-3."""
    out = []
    for table, spec in TABLES.items():
        for case, groups in spec["columns"].items():
            analysis = analysis_of(case)
            for kind, printed in groups.items():
                for item, component, text, value in _entries(analysis, spec["order"], kind, printed):
                    out.append(Comparison(
                        source=table, case=case, item=f"{kind} {item} [{component}]", printed=text,
                        computed=value, tolerance=_tolerance(text, printed),
                        erratum=ERRATA.get((case, kind, item, component))))
    return out


def _entries(analysis: Analysis, order, kind: str, printed):
    """(item, component, printed text, computed value) for one group of a table column."""
    index = [analysis.coordinates.index(name) for name in order]
    if kind == "frequency":
        for mode, text in printed.items():
            yield f"mode {mode}", "ω/ω_n", text, analysis.modes.frequency_ratios[mode - 1]
    elif kind in ("vector", "constrained velocity"):
        for mode, texts in printed.items():
            if kind == "vector":
                values = analysis.modes.scaled[:, mode - 1]
            else:
                values = analysis.constrained[mode - 1].velocity
            for name, i, text in zip(order, index, texts):
                yield f"mode {mode}", name, text, values[i]
    elif kind == "velocity change":
        changes = analysis.velocity_changes
        rows = {"clock 1 only": changes.single[0], "clock 2 only": changes.single[1],
                "same direction": changes.same, "opposite direction": changes.opposite}
        for label, texts in printed.items():
            for mode, text in enumerate(texts, start=1):
                yield label, f"mode {mode}", text, rows[label][mode - 1]
    elif kind == "coupling decay":
        for i, row in enumerate(printed):
            for j, text in enumerate(row):
                yield f"({i + 1},{j + 1})", "C_w", text, analysis.damped.coupling[i, j]
    elif kind == "damped decay":
        for mode, text in enumerate(printed, start=1):
            if text is not None:
                yield f"mode {mode}", "ω_decay/ω_decay pend", text, analysis.damped.decay_ratios[mode - 1]
    else:
        raise ValueError(f"unknown table group {kind!r}")


def _finest(printed) -> int:
    """Most decimals of any value in a (nested) group of printed strings."""
    if isinstance(printed, str):
        return len(printed.partition(".")[2])
    if printed is None:
        return 0
    values = printed.values() if isinstance(printed, dict) else printed
    return max(_finest(v) for v in values)


def _tolerance(text: str, group, *, approximate: bool = False) -> float:
    """Half a unit of the printed precision (a whole unit for an "about" figure)."""
    decimals = _finest(group) if abs(float(text)) in (0.0, 1.0) else _finest(text)
    return (1.0 if approximate else 0.5) * 10.0**-decimals * (1.0 + 1e-9)


@dataclass(frozen=True)
class Quote:
    """A figure quoted in the paper's text and how to recompute it."""

    section: str
    case: str
    item: str
    printed: str
    compute: Callable[[Analysis], float]
    erratum: str | None = None
    approximate: bool = False


def _mean_speed(mode: int) -> Callable[[Analysis], float]:
    return lambda a: float(np.mean(a.constrained[mode - 1].pendulum_speeds(a.assembled)))


def _pendulum_speed(mode: int, clock: int) -> Callable[[Analysis], float]:
    return lambda a: float(a.constrained[mode - 1].pendulum_speeds(a.assembled)[clock - 1])


def _decay(mode: int) -> Callable[[Analysis], float]:
    return lambda a: float(a.damped.decay_ratios[mode - 1])


def _quotient(top, bottom) -> Callable[[Analysis], float]:
    return lambda a: top(a) / bottom(a)


def _speed_along_velocity_change(a: Analysis) -> float:
    return float(a.constrain(velocity_change_direction(a.assembled)).pendulum_speeds(a.assembled)[0])


def _speed_along_x_axis(a: Analysis) -> float:
    return float(a.constrain(np.eye(a.assembled.size)[0]).pendulum_speeds(a.assembled)[0])


QUOTES = (
    Quote("Sec. 4.5", "sliding-pivot", "non-clocklike / clocklike modal decay rate", "5.5",
          lambda a: float(a.damped.coupling[0, 0] / a.damped.coupling[1, 1])),
    Quote("Sec. 4.6", "sliding-pivot", "constrained pendulum speed along the x-axis", "1.0", _speed_along_x_axis),
    Quote("Sec. 4.6", "sliding-pivot", "constrained pendulum speed along Δẋ (about)", "0.75",
          _speed_along_velocity_change, approximate=True),
    Quote("Sec. 4.6", "sliding-pivot", "constrained pendulum speed along x(2)", "0.44", _pendulum_speed(2, 1)),
    Quote("Sec. 5.3", "table1-sluggish", "mean constrained pendulum speed, mode 2", "0.908", _mean_speed(2)),
    Quote("Sec. 5.3", "table1-sluggish", "pendulum 3's constrained speed, mode 2", "0.772", _pendulum_speed(2, 2)),
    Quote("Sec. 6.3", "table2-identical", "mean constrained pendulum speed, mode 4", "0.986", _mean_speed(4)),
    Quote("Sec. 6.4", "table2-identical", "ω_decay[4] / ω_decay pend", "1.018", _decay(4)),
    Quote("Sec. 6.4", "table2-identical", "ω_decay[5] / ω_decay pend", "2.756", _decay(5),
          erratum="recomputes as 2.7567 (2.757): off by 2e-4, the ratio 0.37 holds"),
    Quote("Sec. 6.4", "table2-identical", "decay-rate ratio [4]/[5]", "0.37", _quotient(_decay(4), _decay(5))),
    Quote("Sec. 6.4", "table2-sluggish", "ω_decay[4] / ω_decay pend", "1.228", _decay(4)),
    Quote("Sec. 6.4", "table2-sluggish", "ω_decay[5] / ω_decay pend", "2.462", _decay(5)),
    Quote("Sec. 6.4", "table2-sluggish", "decay-rate ratio [4]/[5]", "0.51", _quotient(_decay(4), _decay(5)),
          erratum="1.228/2.462 = 0.499: the text's 0.51 is an arithmetic slip"),
    Quote("Sec. 6.4", "table2-identical", "mean constrained pendulum speed, mode 5", "0.220", _mean_speed(5)),
    Quote("Sec. 6.4", "table2-identical", "speed ratio {4}/{5}", "4.48", _quotient(_mean_speed(4), _mean_speed(5))),
    Quote("Sec. 6.4", "table2-sluggish", "mean constrained pendulum speed, mode 4", "0.740", _mean_speed(4)),
    Quote("Sec. 6.4", "table2-sluggish", "mean constrained pendulum speed, mode 5", "0.236", _mean_speed(5)),
    Quote("Sec. 6.4", "table2-sluggish", "speed ratio {4}/{5}", "3.14", _quotient(_mean_speed(4), _mean_speed(5))),
    Quote("Sec. 6.4", "table2-sluggish", "pendulum 5's constrained speed, mode 4", "0.547", _pendulum_speed(4, 2)),
    Quote("Sec. 7.1", "table1-identical", "decay-rate ratio [2]/[3]", "0.43", _quotient(_decay(2), _decay(3))),
    Quote("Sec. 7.1", "table1-identical", "constrained pendulum speed {3}", "0.440", _pendulum_speed(3, 1)),
    Quote("Sec. 7.1", "table1-identical", "speed ratio {2}/{3}", "2.27", _quotient(_mean_speed(2), _mean_speed(3))),
    Quote("Sec. 7.1", "table3-identical", "decay-rate ratio [2]/[3]", "0.998", _quotient(_decay(2), _decay(3))),
    Quote("Sec. 7.1", "table3-identical", "speed ratio {2}/{3}", "0.999", _quotient(_mean_speed(2), _mean_speed(3))),
    Quote("Sec. 7.1", "table1-sluggish", "decay-rate ratio [2]/[3]", "0.47", _quotient(_decay(2), _decay(3))),
    Quote("Sec. 7.1", "table3-sluggish", "decay-rate ratio [2]/[3]", "1.16", _quotient(_decay(2), _decay(3))),
    Quote("Sec. 7.1", "table1-sluggish", "speed ratio {2}/{3}", "2.02", _quotient(_mean_speed(2), _mean_speed(3))),
    Quote("Sec. 7.1", "table3-sluggish", "mean constrained pendulum speed, mode 2", "0.463", _mean_speed(2)),
    Quote("Sec. 7.1", "table3-sluggish", "mean constrained pendulum speed, mode 3", "0.677", _mean_speed(3),
          erratum="the mean of Table 3's own 0.07883 and 1.27628 is 0.6776 (0.678)"),
    Quote("Sec. 7.1", "table3-sluggish", "speed ratio {2}/{3}", "0.68", _quotient(_mean_speed(2), _mean_speed(3))),
    Quote("Sec. 7.1", "table3-sluggish", "pendulum 1's constrained speed, mode 3", "0.079", _pendulum_speed(3, 1)),
)


def quote_comparisons() -> list[Comparison]:
    """Every figure of :data:`QUOTES`, recomputed."""
    return [Comparison(source=q.section, case=q.case, item=q.item, printed=q.printed,
                       computed=q.compute(analysis_of(q.case)),
                       tolerance=_tolerance(q.printed, q.printed, approximate=q.approximate),
                       erratum=q.erratum)
            for q in QUOTES]


def all_comparisons() -> list[Comparison]:
    """Tables 1-3, then the quoted figures."""
    return table_comparisons() + quote_comparisons()

"""The paper's cases as ready systems, by name.

The dimensionless ratios are Senator's (Secs. 4.2, 5.2, 6.2, 6.4, 7.1); the SI scales that
they leave free are ours: a 1 s nominal period (ω_n pend = 2π rad/s, Sec. 5.2), a 1 kg
pendulum and a 1 mN·s escapement impulse, which give a limit-cycle amplitude of about 1 cm
on a 24.6 cm pendulum.

===================  =============================================================
``fixed-pivot``      one clock on a fixed pivot (Sec. 3, Fig. 3)
``sliding-pivot``    one clock on a sliding support, μ = 33 (Sec. 4, Figs. 4-6)
``table1-*``         two clocks on a sliding support, no cases (Sec. 5, Table 1)
``table2-*``         two clocks in pivoted cases on a sliding support (Sec. 6, Table 2)
``table3-*``         Table 1 with 14 × the support mass (Sec. 7.1, Table 3)
===================  =============================================================

``*-identical`` has identical clocks; ``*-sluggish`` makes clock 1 (and, in Table 2, case 2 of
the paper, our ``u2``) more sluggish by the half-differences of Secs. 5.2 and 6.4.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

from .dimensionless import CaseParameters, PaperParameters
from .params import System

SLUGGISH_PENDULUM = {"length": 0.008, "mass": 0.004, "alpha": 0.10,
                     "c_pivot": 0.08, "c_air": 0.08, "impulse": -0.12}
"""Sec. 5.2's half-differences: all make clock 1 more sluggish (ε_e is 100 × ε_e ref)."""

SLUGGISH_CASE = {"mass": -0.20, "alpha": -0.08, "c_pivot": -0.08, "c_air": -0.08,
                 "length": -0.10, "offset": -0.06}
"""Sec. 6.4's case half-differences (making the second clock's case more sluggish)."""

SLIDING = PaperParameters(n_clocks=1, mu=33.0, f_sp=0.7, f_decay=14.0)
TABLE1 = replace(SLIDING, n_clocks=2)
TABLE2 = replace(TABLE1, mu=25.0, f_sp=0.4, case=CaseParameters())
TABLE3_SUPPORT_MASS_FACTOR = 14.0
"""Sec. 7.1: the support mass × 14 (the former f_decay), k_sup and c_sup unchanged."""


def _table3(parameters: PaperParameters) -> System:
    system = parameters.to_system()
    heavier = replace(system.support, mass=TABLE3_SUPPORT_MASS_FACTOR * system.support.mass)
    return replace(system, support=heavier)


def _sluggish(parameters: PaperParameters) -> PaperParameters:
    case = parameters.case and replace(parameters.case, epsilon=SLUGGISH_CASE)
    return replace(parameters, epsilon=SLUGGISH_PENDULUM, case=case)


_PRESETS: dict[str, tuple[str, Callable[[], System]]] = {
    "fixed-pivot": ("one clock on a fixed pivot (Sec. 3)",
                    lambda: replace(SLIDING, mu=None).to_system()),
    "sliding-pivot": ("one clock on a sliding support, μ = 33, f_sp = 0.7, f_decay = 14 (Sec. 4)",
                      SLIDING.to_system),
    "table1-identical": ("two identical clocks on a sliding support (Sec. 5, Table 1)",
                         TABLE1.to_system),
    "table1-sluggish": ("Table 1 with clock 1 sluggish (Sec. 5.2 half-differences)",
                        lambda: _sluggish(TABLE1).to_system()),
    "table2-identical": ("two identical clocks in pivoted cases, μ = 25, μ_case = 85 (Sec. 6, Table 2)",
                         TABLE2.to_system),
    "table2-sluggish": ("Table 2 with clock 1 and the other case sluggish (Secs. 5.2, 6.4)",
                        lambda: _sluggish(TABLE2).to_system()),
    "table3-identical": ("Table 1 identical with 14 × the support mass (Sec. 7.1, Table 3)",
                         lambda: _table3(TABLE1)),
    "table3-sluggish": ("Table 1 sluggish with 14 × the support mass (Sec. 7.1, Table 3)",
                        lambda: _table3(_sluggish(TABLE1))),
}


def preset_names() -> tuple[str, ...]:
    """The preset names, in the paper's order."""
    return tuple(_PRESETS)


def preset_description(name: str) -> str:
    """One line on what preset ``name`` is."""
    return _PRESETS[_known(name)][0]


def preset(name: str) -> System:
    """The system of preset ``name`` (see :func:`preset_names`).

    Raises
    ------
    ValueError
        For an unknown name; the message lists the known ones.
    """
    return _PRESETS[_known(name)][1]()


def _known(name: str) -> str:
    if name not in _PRESETS:
        raise ValueError(f"unknown preset {name!r}; known presets: {', '.join(_PRESETS)}")
    return name

"""The paper's dimensionless parameters (Eqs. 3, 10, 18) ⇄ SI systems.

Senator describes every model by ratios to the average pendulum: the support-to-pendulum
mass ratio μ, the frequency and decay-rate ratios f_sp and f_decay, the air share f_air of the
pendulum damping, sin γ_pend, and half-difference parameters ε_p = (p₁ − p₂)/(p₁ + p₂) that
make clock 1 differ from clock 2.  :class:`PaperParameters` holds them with the SI scales
that the ratios leave free (period, pendulum mass, impulse, g) and converts to a
:class:`System`; :meth:`PaperParameters.from_system` reports a system in these terms.

For N clocks the support definitions of Eq. (10) are multiplied by N, as the paper doubles
them for two clocks: support mass N μ m, ω_n sup = √(k / M_total),
ω_decay sup = (c + Σ c_air) / (2 M_total) with M_total the mass of everything that moves
with the support (support, pendulums and cases).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType
from typing import Mapping

from .params import STANDARD_GRAVITY, Case, Clock, InvalidSystemError, Pendulum, Support, System
from .reference import reference_clock

PENDULUM_EPSILONS = tuple(f.name for f in fields(Pendulum))
CASE_EPSILONS = tuple(f.name for f in fields(Case))


def _frozen(mapping: Mapping[str, float], allowed: tuple[str, ...], path: str) -> Mapping[str, float]:
    for key in mapping:
        if key not in allowed:
            raise InvalidSystemError(f"{path}.{key}", f"unknown parameter (allowed: {', '.join(allowed)})")
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True)
class CaseParameters:
    """Clock-case ratios of Eq. (18) (defaults: Sec. 6.2).

    Parameters
    ----------
    mass_ratio : float
        μ_case = m_case / m.
    alpha : float
        α_case.
    offset_ratio : float
        o_case / e (pendulum pivot below the case pivot, in pendulum lengths).
    frequency_ratio : float
        ω_n case / ω_n pend, with ω_n case = √[(m_case g/e_case) / (m_case(1+α_case))].
    decay_ratio : float
        ω_decay case / ω_decay pend, ω_decay case = (c_pivot case + c_air case)/[2 m_case(1+α_case)].
    f_air : float
        c_air case / (c_air case + c_pivot case).
    epsilon : mapping
        Half-differences of the case fields (``mass``, ``length``, ``alpha``, ``c_pivot``,
        ``c_air``, ``offset``); two clocks only.
    """

    mass_ratio: float = 85.0
    alpha: float = 0.4
    offset_ratio: float = 1.0
    frequency_ratio: float = 0.5
    decay_ratio: float = 10.0
    f_air: float = 0.5
    epsilon: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "epsilon", _frozen(self.epsilon, CASE_EPSILONS, "case.epsilon"))


@dataclass(frozen=True)
class PaperParameters:
    """A clock system in the paper's dimensionless parameters, plus the free SI scales.

    Parameters
    ----------
    n_clocks : int
        Number of clocks.
    mu : float or None
        μ = m_sup / m per clock (Eq. 10); None for a fixed support.
    alpha : float
        α of the average pendulum.
    f_sp, f_decay : float
        ω_n sup / ω_n pend and ω_decay sup / ω_decay pend (Eq. 10, ×N).
    f_air : float
        c_air / (c_air + c_pivot) of the average pendulum.
    sin_gamma : float
        sin γ_pend = ω_decay pend / ω_n pend (Eq. 3).
    epsilon : mapping
        Pendulum half-differences by field name (``length`` is the paper's ε_e, ``impulse``
        its ε_I); p₁ = p(1+ε), p₂ = p(1−ε).  Two clocks only.
    case : CaseParameters or None
        Pivoted clock cases (Sec. 6), or None for cases clamped to the support.
    period : float
        2π/ω_n pend, s.
    pendulum_mass : float
        m, kg.
    impulse : float
        I, N·s (sets the amplitude scale: v_P ∝ I, Eq. 8).
    gravity : float
        g, m/s².
    """

    n_clocks: int = 2
    mu: float | None = 33.0
    alpha: float = 0.01
    f_sp: float = 0.7
    f_decay: float = 14.0
    f_air: float = 0.5
    sin_gamma: float = 0.005
    epsilon: Mapping[str, float] = field(default_factory=dict)
    case: CaseParameters | None = None
    period: float = 1.0
    pendulum_mass: float = 1.0
    impulse: float = 0.001
    gravity: float = STANDARD_GRAVITY

    def __post_init__(self):
        object.__setattr__(self, "epsilon", _frozen(self.epsilon, PENDULUM_EPSILONS, "epsilon"))
        if self.n_clocks < 1:
            raise InvalidSystemError("n_clocks", "at least one clock is required")
        uses_epsilon = any(self.epsilon.values()) or (self.case is not None and any(self.case.epsilon.values()))
        if uses_epsilon and self.n_clocks != 2:
            raise InvalidSystemError("epsilon", "half-difference parameters need exactly two clocks")

    def to_system(self) -> System:
        """The SI system these parameters describe (Eqs. 3, 10, 18)."""
        n, m, g = self.n_clocks, self.pendulum_mass, self.gravity
        omega_n = 2.0 * math.pi / self.period
        omega_decay = self.sin_gamma * omega_n
        c_total = 2.0 * m * (1.0 + self.alpha) * omega_decay
        average = Pendulum(mass=m, length=g / ((1.0 + self.alpha) * omega_n**2), alpha=self.alpha,
                           c_pivot=(1.0 - self.f_air) * c_total, c_air=self.f_air * c_total,
                           impulse=self.impulse)
        signs = (1.0, -1.0) if n == 2 else (0.0,) * n
        average_case = self._average_case(average, omega_n, omega_decay)
        clocks = []
        for sign in signs:
            pendulum = _deviate(average, self.epsilon, sign)
            case = None if average_case is None else _deviate(average_case, self.case.epsilon, sign)
            clocks.append(Clock(pendulum=pendulum, case=case))
        support = None if self.mu is None else self._support(average, average_case, omega_n, omega_decay)
        return System(clocks=tuple(clocks), support=support, gravity=g)

    def _average_case(self, pendulum: Pendulum, omega_n: float, omega_decay: float) -> Case | None:
        if self.case is None:
            return None
        p = self.case
        mass = p.mass_ratio * pendulum.mass
        c_total = p.decay_ratio * omega_decay * 2.0 * mass * (1.0 + p.alpha)
        return Case(mass=mass, length=self.gravity / ((1.0 + p.alpha) * (p.frequency_ratio * omega_n) ** 2),
                    alpha=p.alpha, c_pivot=(1.0 - p.f_air) * c_total, c_air=p.f_air * c_total,
                    offset=p.offset_ratio * pendulum.length)

    def _support(self, pendulum: Pendulum, case: Case | None, omega_n: float, omega_decay: float) -> Support:
        n = self.n_clocks
        support_mass = n * self.mu * pendulum.mass
        moving = support_mass + n * pendulum.mass + (0.0 if case is None else n * case.mass)
        air = n * pendulum.c_air + (0.0 if case is None else n * case.c_air)
        damping = 2.0 * moving * self.f_decay * omega_decay - air
        if damping < 0.0:
            raise InvalidSystemError("f_decay", f"too small: the support damping would be negative ({damping:.4g} N·s/m)")
        return Support(mass=support_mass, stiffness=(self.f_sp * omega_n) ** 2 * moving, damping=damping)

    @classmethod
    def from_system(cls, system: System) -> PaperParameters:
        """Report ``system`` in the paper's terms (the inverse of :meth:`to_system`).

        Raises
        ------
        InvalidSystemError
            If the system has no such description: some clocks with a case and some
            without, or more than two clocks that are not identical.
        """
        n, g = system.n_clocks, system.gravity
        with_case = [c.case is not None for c in system.clocks]
        if any(with_case) and not all(with_case):
            raise InvalidSystemError("clock", "no paper parameters: some clocks have a case and some do not")
        pendulums = [c.pendulum for c in system.clocks]
        cases = [c.case for c in system.clocks] if all(with_case) else None
        if n > 2 and (len(set(pendulums)) > 1 or (cases and len(set(cases)) > 1)):
            raise InvalidSystemError("clock", "no paper parameters: more than two clocks that are not identical")
        pend = system.reference_pendulum
        reference = reference_clock(pend, g)
        omega_n, omega_decay = reference.omega_n, reference.omega_decay
        case_params = None
        if cases:
            mean_case = Case(**{f.name: sum(getattr(c, f.name) for c in cases) / n for f in fields(Case)})
            omega_case = math.sqrt(g / (mean_case.length * (1.0 + mean_case.alpha)))
            c_case = mean_case.c_pivot + mean_case.c_air
            case_params = CaseParameters(
                mass_ratio=mean_case.mass / pend.mass, alpha=mean_case.alpha,
                offset_ratio=mean_case.offset / pend.length, frequency_ratio=omega_case / omega_n,
                decay_ratio=c_case / (2.0 * mean_case.mass * (1.0 + mean_case.alpha)) / omega_decay,
                f_air=mean_case.c_air / c_case if c_case else 0.0,
                epsilon=_half_differences(cases) if n == 2 else {})
        mu = f_sp = f_decay = None
        if system.support is not None:
            s = system.support
            moving = s.mass + n * pend.mass + (n * case_params.mass_ratio * pend.mass if cases else 0.0)
            air = sum(p.c_air for p in pendulums) + (sum(c.c_air for c in cases) if cases else 0.0)
            mu = s.mass / (n * pend.mass)
            f_sp = math.sqrt(s.stiffness / moving) / omega_n
            f_decay = (s.damping + air) / (2.0 * moving) / omega_decay
        c_total = pend.c_pivot + pend.c_air
        return cls(n_clocks=n, mu=mu, alpha=pend.alpha,
                   f_sp=f_sp if f_sp is not None else cls.f_sp,
                   f_decay=f_decay if f_decay is not None else cls.f_decay,
                   f_air=pend.c_air / c_total if c_total else 0.0,
                   sin_gamma=reference.sin_gamma,
                   epsilon=_half_differences(pendulums) if n == 2 else {},
                   case=case_params, period=2.0 * math.pi / omega_n, pendulum_mass=pend.mass,
                   impulse=pend.impulse, gravity=g)

    def to_dict(self) -> dict:
        """JSON-ready: the ratios and scales (support ratios null on a fixed support)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("epsilon", "case")}
        if self.mu is None:
            out.update(f_sp=None, f_decay=None)
        out["epsilon"] = dict(self.epsilon)
        if self.case is not None:
            out["case"] = {f.name: getattr(self.case, f.name) for f in fields(self.case) if f.name != "epsilon"}
            out["case"]["epsilon"] = dict(self.case.epsilon)
        else:
            out["case"] = None
        return out


def _deviate(average, epsilon: Mapping[str, float], sign: float):
    """p(1 + sign·ε_p) for every field with a half-difference."""
    return replace(average, **{name: getattr(average, name) * (1.0 + sign * eps) for name, eps in epsilon.items()})


def _half_differences(parts) -> dict[str, float]:
    """ε_p = (p₁ − p₂)/(p₁ + p₂) for each field of two pendulums or cases (zero ones left out)."""
    first, second = parts
    out = {}
    for f in fields(first):
        a, b = getattr(first, f.name), getattr(second, f.name)
        if a != b:
            out[f.name] = (a - b) / (a + b)
    return out

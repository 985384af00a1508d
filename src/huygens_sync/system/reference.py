"""The reference clock: the average pendulum on a fixed pivot, solved exactly (Sec. 3).

Between firings the pendulum obeys Eq. (1); each zero crossing adds Δv = I/[m(1+α)] to the
speed (Eq. 2).  Over one half-cycle the post-firing speed maps as
``v⁺_{j+1} = e^{−π tan γ} v⁺_j + Δv`` (Eq. 6), whose fixed point is the limit-cycle peak
speed v_P of Eq. (8) and whose slope, ``e^{−π tan γ}``, is the return-map multiplier.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from .params import Pendulum


def limit_cycle_speed(velocity_jump: float, sin_gamma: float) -> float:
    """v_P = Δv / (1 − e^{−π tan γ}) (Eq. 8): post-firing speed of the limit cycle."""
    return velocity_jump / -math.expm1(-math.pi * math.tan(math.asin(sin_gamma)))


@dataclass(frozen=True)
class ReferenceClock:
    """The paper's reference numbers (Eqs. 3, 8, 9).

    Attributes
    ----------
    omega_n : float
        ω_n pend, rad/s.
    omega_decay : float
        ω_decay pend, 1/s.
    sin_gamma : float
        sin γ_pend = ω_decay/ω_n.
    omega_nd : float
        Damped frequency √(ω_n² − ω_decay²), rad/s: the clock's running frequency.
    period : float
        T_nd pend = 2π/ω_nd, s: the limit-cycle period (two firings).
    velocity_jump : float
        Δv = I/[m(1+α)], m/s.
    v_P : float
        Limit-cycle post-firing (peak) speed, m/s (Eq. 8).
    x_A : float
        Limit-cycle displacement amplitude, m (Eq. 9).
    multiplier : float
        e^{−π tan γ}: the return map's slope; a deviation from v_P shrinks by this factor
        at each firing.
    """

    omega_n: float
    omega_decay: float
    sin_gamma: float
    omega_nd: float
    period: float
    velocity_jump: float
    v_P: float
    x_A: float
    multiplier: float

    @property
    def gamma(self) -> float:
        """γ_pend, rad."""
        return math.asin(self.sin_gamma)

    def to_dict(self) -> dict:
        return asdict(self) | {"gamma": self.gamma}


def reference_clock(pendulum: Pendulum, gravity: float) -> ReferenceClock:
    """Solve the fixed-pivot clock of ``pendulum`` exactly (Eqs. 3, 8, 9)."""
    omega_n = pendulum.natural_frequency(gravity)
    omega_decay = pendulum.decay_rate
    sin_gamma = omega_decay / omega_n
    gamma = math.asin(sin_gamma)
    tan_gamma = math.tan(gamma)
    velocity_jump = pendulum.impulse / (pendulum.mass * (1.0 + pendulum.alpha))
    one_minus_multiplier = -math.expm1(-math.pi * tan_gamma)
    omega_nd = math.sqrt(omega_n**2 - omega_decay**2)
    return ReferenceClock(
        omega_n=omega_n, omega_decay=omega_decay, sin_gamma=sin_gamma, omega_nd=omega_nd,
        period=2.0 * math.pi / omega_nd, velocity_jump=velocity_jump,
        v_P=limit_cycle_speed(velocity_jump, sin_gamma),
        x_A=(velocity_jump / omega_n) * math.exp(-(math.pi / 2 - gamma) * tan_gamma) / one_minus_multiplier,
        multiplier=1.0 - one_minus_multiplier,
    )

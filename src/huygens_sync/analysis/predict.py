"""The synchronization verdict and the ratios it rests on (Secs. 4.7, 5.3, 6.3-6.4, 7.1).

Senator's argument, made into a rule:

1. Friction: the clocklike mode with the smallest damped decay rate is the *favoured* mode;
   the decay-rate ratio is its decay rate over the smallest of all other modes'.  "A
   necessary condition for synchronization to be predicted is that one modal decay rate be
   significantly less than all others" (Sec. 7.1).  A rigid-body mode (a free support's
   translation) is not one of them: no escapement excites it and its displacement never
   decays, whatever its friction.
2. Escapement: the speed ratio is the favoured mode's mean constrained pendulum speed over
   the largest mean of the other clocklike modes (Sec. 4.6 constrained systems).
3. Restart: the smallest constrained pendulum speed in the favoured mode must stay clear of
   a restart threshold (Secs. 4.6, 5.3, 7.1).

Both ratios decisive -> ``synchronize`` (or ``uncertain`` if a pendulum would swing near the
restart threshold); neither, and no clocklike mode clearly ahead on speed -> ``no-synchronization``;
anything in between -> ``uncertain``.  A single clock has nothing to synchronize:
``not-applicable``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..vocabulary import PendulumPhase, Verdict


@dataclass(frozen=True)
class PredictionThresholds:
    """The numbers that decide, with defaults set between the paper's six table cases.

    Attributes
    ----------
    decay_ratio : float
        Largest decay-rate ratio that counts as "significantly less": the synchronizing
        cases have 0.43 (Table 1 identical), 0.47 (Table 1 sluggish), 0.37 and 0.51
        (Table 2); Table 3 has 0.998 (identical) and 0.90 (sluggish).  0.67 lies between
        (about their geometric mean, √(0.51 · 0.90)).
    speed_ratio : float
        Smallest speed ratio that counts as "significantly greater": synchronizing cases
        have 2.27, 2.02, 4.48 and 3.14; Table 3 has 0.999 and 1.46, which Sec. 7.1 "might"
        judge significant but does not call a prediction.  1.75 ≈ √(2.02 · 1.46).
    restart_speed : float
        Constrained pendulum speed (units of v_P) below which a real clock would likely stop
        (Sec. 7.2).  The paper judges 0.44, 0.547 and 0.772 "significantly above a restart
        threshold" and 0.079 not: 0.2 lies between (√(0.079 · 0.44) ≈ 0.19).
    """

    decay_ratio: float = 0.67
    speed_ratio: float = 1.75
    restart_speed: float = 0.2


@dataclass(frozen=True)
class Prediction:
    """What the approximate theory predicts.

    Attributes
    ----------
    verdict : Verdict
        ``synchronize``, ``no-synchronization``, ``uncertain`` or ``not-applicable``.
    mode : int
        1-based number of the favoured clocklike mode (the one the ratios rest on).
    pendulum_phase : PendulumPhase
        Its pendulum phase pattern (``same``, ``opposite``, ``mixed``, ``single``).
    decay_rate_ratio : float or None
        ω_decay[favoured] / min over the other modes; None for a one-mode system.
    speed_ratio : float or None
        Mean constrained pendulum speed of the favoured mode over the largest of the other
        clocklike modes'; None with one clock or where undefined.
    min_pendulum_speed : float or None
        Smallest constrained pendulum speed of the favoured mode, units of v_P.
    reason : str
        One sentence on why.
    """

    verdict: Verdict
    mode: int
    pendulum_phase: PendulumPhase
    decay_rate_ratio: float | None
    speed_ratio: float | None
    min_pendulum_speed: float | None
    reason: str

    def to_dict(self) -> dict:
        return asdict(self)


def predict(*, decay_ratios: np.ndarray, clocklike: tuple[bool, ...], pendulum_phase: tuple[str, ...],
            pendulum_speeds: list[np.ndarray | None], rigid_body: tuple[bool, ...] = (),
            thresholds: PredictionThresholds = PredictionThresholds()) -> Prediction:
    """Apply the rule of the module docstring.

    Parameters
    ----------
    decay_ratios : ndarray, shape (n,)
        Damped decay rates ω_decay[k] / ω_decay pend, per undamped mode.
    clocklike, pendulum_phase : tuple
        Per mode, from :class:`~huygens_sync.analysis.modes.UndampedModes`.
    pendulum_speeds : list
        Per mode, constrained pendulum speeds (units of v_P) or None without a limit cycle.
    rigid_body : tuple of bool, optional
        Per mode, whether it is a rigid-body mode, left out of the decay-rate ratio (default:
        none is).
    thresholds : PredictionThresholds
    """
    clock_modes = [k for k, is_clock in enumerate(clocklike) if is_clock]
    favoured = min(clock_modes, key=lambda k: decay_ratios[k])
    rigid = set(np.flatnonzero(rigid_body))
    others = [decay_ratios[k] for k in range(len(decay_ratios)) if k != favoured and k not in rigid]
    decay_ratio = float(decay_ratios[favoured] / min(others)) if others else None
    speeds = [None if v is None else [float(x) for x in v] for v in pendulum_speeds]   # a few floats
    mean_speed = {k: sum(speeds[k]) / len(speeds[k]) if speeds[k] is not None else 0.0 for k in clock_modes}
    min_speed = min(speeds[favoured]) if speeds[favoured] is not None else None
    rivals = [mean_speed[k] for k in clock_modes if k != favoured]
    speed_ratio = _ratio(mean_speed[favoured], max(rivals)) if rivals else None
    name = f"mode {favoured + 1} ({_phase_words(pendulum_phase[favoured])})"

    def made(verdict: Verdict, reason: str) -> Prediction:
        return Prediction(verdict=verdict, mode=favoured + 1, pendulum_phase=pendulum_phase[favoured],
                          decay_rate_ratio=decay_ratio, speed_ratio=speed_ratio,
                          min_pendulum_speed=min_speed, reason=reason)

    if len(clock_modes) == 1:
        return made(Verdict.NOT_APPLICABLE, f"one clock has nothing to synchronize; constrained to its clocklike "
                                      f"{name} its pendulum swings at {_speed(min_speed)} v_P")
    decay_ok = decay_ratio is not None and decay_ratio <= thresholds.decay_ratio
    speed_ok = speed_ratio is not None and speed_ratio >= thresholds.speed_ratio
    decay_words = f"decay-rate ratio {decay_ratio:.3g}"
    speed_words = f"constrained pendulum speed ratio {_speed(speed_ratio)}"
    restart_risk = min_speed is None or min_speed < thresholds.restart_speed
    restart_words = (f"; a pendulum would swing at only {_speed(min_speed)} v_P, "
                     f"below the restart threshold {thresholds.restart_speed:g}")
    if decay_ok and speed_ok:
        if restart_risk:
            return made(Verdict.UNCERTAIN, f"friction and escapements favour {name} ({decay_words}, "
                                     f"{speed_words}){restart_words}")
        return made(Verdict.SYNCHRONIZE, f"{name} decays markedly slower than every other mode ({decay_words} "
                                   f"≤ {thresholds.decay_ratio:g}) and its constrained pendulums swing "
                                   f"faster than in any other clocklike mode ({speed_words} ≥ "
                                   f"{thresholds.speed_ratio:g}), so the clocks should lock in it")
    if decay_ok:
        return made(Verdict.UNCERTAIN, f"friction favours {name} ({decay_words}) but the escapements do not "
                                 f"clearly ({speed_words} < {thresholds.speed_ratio:g})")
    best_by_speed = max(clock_modes, key=lambda k: mean_speed[k])
    lead = _ratio(mean_speed[best_by_speed], max(v for k, v in mean_speed.items() if k != best_by_speed))
    if speed_ok or lead is None or lead >= thresholds.speed_ratio:
        return made(Verdict.UNCERTAIN, f"the escapements favour mode {best_by_speed + 1} but no mode decays "
                                 f"markedly slower than the others ({decay_words} > {thresholds.decay_ratio:g})")
    return made(Verdict.NO_SYNCHRONIZATION,
                f"no clocklike mode decays markedly slower than the others ({decay_words} > "
                f"{thresholds.decay_ratio:g}) and the constrained pendulum speeds favour none "
                f"clearly (best ratio {_speed(lead)} < {thresholds.speed_ratio:g})"
                + (restart_words if restart_risk else ""))


def _ratio(a: float, b: float) -> float | None:
    return a / b if b > 0 else None


def _speed(value: float | None) -> str:
    return "undefined" if value is None else f"{value:.3g}"


def _phase_words(phase: str) -> str:
    return {"same": "pendulums in the same phase", "opposite": "pendulums in opposite phase",
            "mixed": "mixed pendulum phases", "single": "one pendulum"}[phase]

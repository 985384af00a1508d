"""analyze(): all of the paper's related systems for one clock system, and the prediction."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..system.assemble import AssembledSystem, assemble
from ..system.dimensionless import PaperParameters
from ..system.params import InvalidSystemError, System
from .constrained import ConstrainedMotion, constrained_motion
from .damping import DampedModes, damped_modes
from .escapement import VelocityChanges, modal_velocity_changes
from .modes import UndampedModes, undamped_modes
from .predict import Prediction, PredictionThresholds, predict
from ..system.reference import ReferenceClock


@dataclass(frozen=True)
class Analysis:
    """The related systems of Secs. 3-4 for one system, and the prediction of Secs. 5-7.

    Attributes
    ----------
    system : System
    assembled : AssembledSystem
        M, C, K, impulse vectors.
    reference : ReferenceClock
        The average pendulum on a fixed pivot (Eqs. 3, 8, 9).
    modes : UndampedModes
        Related dissipationless linear system (Eq. 12).
    velocity_changes : VelocityChanges
        Related dissipationless nonlinear system (Eq. 14).
    damped : DampedModes
        Related damped linear system (Sec. 4.5).
    constrained : tuple of ConstrainedMotion
        Modally constrained single-DOF system along each modal vector (Sec. 4.6).
    prediction : Prediction
    """

    system: System
    assembled: AssembledSystem
    reference: ReferenceClock
    modes: UndampedModes
    velocity_changes: VelocityChanges
    damped: DampedModes
    constrained: tuple[ConstrainedMotion, ...]
    prediction: Prediction

    @property
    def coordinates(self) -> tuple[str, ...]:
        return self.assembled.coordinates

    def constrain(self, direction) -> ConstrainedMotion:
        """The constrained system along any ``direction`` (a sequence over :attr:`coordinates`)."""
        return constrained_motion(self.assembled, direction)

    def to_dict(self) -> dict:
        """JSON-ready summary: vectors keyed by coordinate name, ratios to the reference clock."""
        names = self.coordinates
        pendulums = [names[i] for i in self.assembled.pendulum_index]
        changes = self.velocity_changes
        modes = []
        for k in range(len(names)):
            change = {name: float(changes.single[i, k]) for i, name in enumerate(pendulums)}
            change["same"] = float(changes.same[k])
            if changes.opposite is not None:
                change["opposite"] = float(changes.opposite[k])
            constrained = self.constrained[k]
            speeds = constrained.pendulum_speeds(self.assembled)
            modes.append({
                "number": k + 1,
                "frequency_ratio": float(self.modes.frequency_ratios[k]),
                "clocklike": self.modes.clocklike[k],
                "rigid_body": self.modes.rigid_body[k],
                "pendulum_phase": self.modes.pendulum_phase[k],
                "vector": _keyed(names, self.modes.scaled[:, k]),
                "decay_rate_ratio": float(self.damped.decay_ratios[k]),
                "damped_frequency_ratio": float(self.damped.frequency_ratios[k]),
                "overdamped": self.damped.overdamped[k],
                "velocity_change": change,
                "constrained_velocity": None if constrained.velocity is None else _keyed(names, constrained.velocity),
                "mean_pendulum_speed": None if speeds is None else float(np.mean(speeds)),
            })
        try:
            dimensionless = PaperParameters.from_system(self.system).to_dict()
        except InvalidSystemError:
            dimensionless = None
        return {
            "coordinates": list(names),
            "reference": self.reference.to_dict(),
            "modes": modes,
            "coupling_decay_rates": self.damped.coupling.tolist(),
            "prediction": self.prediction.to_dict(),
            "dimensionless": dimensionless,
        }


def analyze(system: System, *, thresholds: PredictionThresholds = PredictionThresholds()) -> Analysis:
    """Form every related system of ``system`` and predict whether its clocks synchronize.

    Raises
    ------
    InvalidSystemError
        If the system is not oscillatory: a clocklike mode of the damped linear system is
        overdamped, so that clock cannot swing (support and case modes may be overdamped).
    """
    assembled = assemble(system)
    modes = undamped_modes(assembled)
    damped = damped_modes(assembled, modes)
    stuck = [k + 1 for k in range(assembled.size) if modes.clocklike[k] and damped.overdamped[k]]
    if stuck:
        raise InvalidSystemError(
            "damping", f"the system is not oscillatory: clocklike mode(s) {', '.join(map(str, stuck))} "
                       f"of the damped linear system are overdamped")
    constrained = tuple(constrained_motion(assembled, modes.vectors[:, k]) for k in range(assembled.size))
    prediction = predict(decay_ratios=damped.decay_ratios, clocklike=modes.clocklike,
                         pendulum_phase=modes.pendulum_phase,
                         pendulum_speeds=[c.pendulum_speeds(assembled) for c in constrained],
                         rigid_body=modes.rigid_body,
                         thresholds=thresholds)
    return Analysis(system=system, assembled=assembled,
                    reference=assembled.reference_clock,
                    modes=modes, velocity_changes=modal_velocity_changes(assembled, modes),
                    damped=damped, constrained=constrained, prediction=prediction)


def _keyed(names, values) -> dict[str, float]:
    return {name: float(v) for name, v in zip(names, values)}

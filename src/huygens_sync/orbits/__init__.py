"""Locked states exactly: periodic orbits of the full impulsive model and their stability.

:mod:`.period` computes the return map and its exact Jacobian (saltation matrices at the
firings), :mod:`.floquet` the multipliers, :mod:`.orbit` finds one orbit by Newton's method,
:mod:`.census` all of them with their basins.
"""

from .census import Basins, Census, locked_states
from .floquet import Multipliers
from .orbit import LockedOrbit, find_orbit
from .period import Firing, OrbitError

__all__ = ["Basins", "Census", "Firing", "LockedOrbit", "Multipliers", "OrbitError", "find_orbit", "locked_states"]

"""Locked states exactly: periodic orbits of the full impulsive model and their stability.

:mod:`.period` computes the return map and its exact Jacobian (saltation matrices at the
firings), :mod:`.floquet` the multipliers, :mod:`.orbit` finds one orbit by Newton's method,
:mod:`.census` all of them with their basins, :mod:`.continuation` follows them as a parameter
changes and locates folds, flips and Neimark-Sacker events, :mod:`.tongue` traces the
locking range (an Arnold tongue).
"""

from .census import Basins, Census, locked_states
from .continuation import BifurcationEvent, Branch, BranchPoint, Continuation, continue_orbit
from .floquet import Multipliers
from .orbit import LockedOrbit, find_orbit
from .period import Firing, OrbitError
from .tongue import ArnoldTongue, arnold_tongue

__all__ = ["ArnoldTongue", "Basins", "BifurcationEvent", "Branch", "BranchPoint", "Census", "Continuation", "Firing", "LockedOrbit",
           "Multipliers", "OrbitError", "arnold_tongue", "continue_orbit", "find_orbit", "locked_states"]

"""A simulation as an xarray Dataset, and its netCDF file.

Layout (all SI units, stated in each variable's ``units``):

* dimension ``crossing``: ``crossing_time``, ``crossing_clock`` (1-based), ``direction``,
  ``speed_before``, ``speed_after``, ``fired`` — every zero crossing;
* dimension ``peak``: ``peak_time``, ``peak_clock``, ``peak_value`` — turning points in the
  diagnostic window;
* dimensions ``time`` × ``coordinate``: ``displacement`` and ``velocity`` — the sampled
  trajectory.

The attributes hold the reference clock, the JSON summary and the system file, so a saved
run can be plotted and understood without the code that made it.
"""

from __future__ import annotations

import json
import os

import numpy as np

from .._files import atomic_write


def simulation_dataset(run):
    """Build the Dataset of a :class:`~huygens_sync.simulation.run.Simulation`."""
    import xarray as xr

    from ..system.config import system_to_toml

    c, p = run.crossings, run.peaks
    n = run.assembled.size
    ref = run.reference
    data = {
        "crossing_time": ("crossing", c.time, {"units": "s", "long_name": "zero-crossing time"}),
        "crossing_clock": ("crossing", c.clock + 1, {"long_name": "clock number (1-based)"}),
        "direction": ("crossing", c.direction, {"long_name": "sign of the crossing velocity"}),
        "speed_before": ("crossing", c.speed_before, {"units": "m/s", "long_name": "|pendulum velocity| before"}),
        "speed_after": ("crossing", c.speed_after, {"units": "m/s", "long_name": "|pendulum velocity| after"}),
        "fired": ("crossing", c.fired.astype(np.int8), {"long_name": "escapement fired (1) or not (0)"}),
        "peak_time": ("peak", p.time, {"units": "s", "long_name": "turning-point time"}),
        "peak_clock": ("peak", p.clock + 1, {"long_name": "clock number (1-based)"}),
        "peak_value": ("peak", p.value, {"units": "m", "long_name": "pendulum displacement at the turning point"}),
        "displacement": (("time", "coordinate"), run.samples[:, :n], {"units": "m"}),
        "velocity": (("time", "coordinate"), run.samples[:, n:], {"units": "m/s"}),
    }
    coords = {"time": ("time", run.sample_times, {"units": "s"}),
              "coordinate": ("coordinate", list(run.coordinates))}
    attrs = {
        "title": "huygens-sync simulation",
        "reference_period_s": ref.period, "reference_omega_n_rad_s": ref.omega_n,
        "reference_v_P_m_s": ref.v_P, "reference_x_A_m": ref.x_A,
        "periods": run.periods,
        "summary_json": json.dumps(run.to_dict()),
        "system_toml": _ascii_toml(system_to_toml(run.system)),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _ascii_toml(text: str) -> str:
    """netCDF-3 attributes are ASCII; non-ASCII can only occur inside TOML strings, as \\uXXXX."""
    return "".join(ch if ord(ch) < 128 else f"\\u{ord(ch):04x}" if ord(ch) < 0x10000 else f"\\U{ord(ch):08x}"
                   for ch in text)


def write_netcdf(dataset, path: str | os.PathLike) -> None:
    """Write netCDF-3 (scipy's writer: no extra dependency); nothing half-written is left."""
    atomic_write(path, lambda temporary: dataset.to_netcdf(temporary, engine="scipy"))

"""How fast are the locked states found?  A benchmark script, not a test.

    python benchmarks/orbits_speed.py [--quick]

Prints one JSON document to stdout (progress notes go to stderr).  Each figure is the median
over several repeats, in this process, after a warm-up that pays numba's compile or cache
load; the repeats are listed too.  The targets of issue #9:

* one orbit with its multipliers (``find_orbit`` from a phase guess, Newton to 1e-10, the
  monodromy and the multipliers): ≤ 2 ms for 3 DOF (table1-sluggish), ≤ 5 ms for 5 DOF
  (table2-sluggish);
* a 200-point continuation (table1-identical's anti-phase state as the support mass grows
  ×14): ≤ 2 s;
* a 24-start census (``locked_states`` of table3-identical, which has four locked states):
  ≤ 1 s.
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform
import statistics
import sys
import time

from threadpoolctl import threadpool_limits

import huygens_sync as hs

TARGETS = {"orbit_3dof_ms": 2.0, "orbit_5dof_ms": 5.0, "continuation_200_s": 2.0, "census_24_s": 1.0}


def note(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def timed(call, repeats: int) -> list[float]:
    seconds = []
    for _ in range(repeats):
        started = time.perf_counter()
        call()
        seconds.append(time.perf_counter() - started)
    return seconds


def summary(seconds: list[float], scale: float, target: float, **extra) -> dict:
    values = [s * scale for s in seconds]
    median = statistics.median(values)
    return {"median": median, "min": min(values), "max": max(values), "repeats": values,
            "target": target, "median_over_target": median / target, "meets_target": median <= target,
            **extra}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats: a smoke run")
    args = parser.parse_args()
    repeats = 3 if args.quick else 15
    sluggish3, sluggish5 = hs.preset("table1-sluggish"), hs.preset("table2-sluggish")
    identical, table3 = hs.preset("table1-identical"), hs.preset("table3-identical")
    results = {}
    with threadpool_limits(limits=1, user_api="blas"):
        note("warm-up (numba compile or cache load)")
        started = time.perf_counter()
        hs.find_orbit(sluggish3, phases=180.0)
        hs.find_orbit(sluggish5, phases=180.0)
        warm_up = time.perf_counter() - started

        for key, system in (("orbit_3dof_ms", sluggish3), ("orbit_5dof_ms", sluggish5)):
            note(f"{key}: find_orbit with multipliers, {repeats} repeats")
            orbit = hs.find_orbit(system, phases=180.0)
            results[key] = summary(timed(lambda: hs.find_orbit(system, phases=180.0), repeats), 1e3,
                                   TARGETS[key], residual=orbit.residual, spectral_radius=orbit.spectral_radius)

        anti = hs.find_orbit(identical, phases=180.0)
        mass = identical.support.mass
        note("continuation_200_s: 200 points, support mass x14")
        branch_points = []

        def continuation():
            result = hs.continue_orbit(identical, "support.mass", 14.0 * mass, steps=200, orbits=(anti,))
            branch_points.append(len(result.branches[0].points))

        results["continuation_200_s"] = summary(timed(continuation, max(3, repeats // 5)), 1.0,
                                                TARGETS["continuation_200_s"], points=branch_points[-1])

        note("census_24_s: 24 starts of table3-identical")
        found = []
        results["census_24_s"] = summary(
            timed(lambda: found.append(len(hs.locked_states(table3, starts=24).orbits)), max(3, repeats // 3)),
            1.0, TARGETS["census_24_s"], orbits_found=found[-1])

    document = {
        "benchmark": "orbits_speed", "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
        "warm_up_seconds": warm_up, "repeats": repeats, "results": results,
        "all_targets_met": all(r["meets_target"] for r in results.values()),
    }
    print(json.dumps(document, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

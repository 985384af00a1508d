"""How fast does a sweep run, against the single-system kernel rate × cores?  A script, not a test.

    python benchmarks/sweep_speed.py [--quick]

A 1000-point sweep of table1-sluggish (support mass × support damping, 40 × 25) for 2000
reference periods each, on all cores, into a fresh Zarr store.  In the same run, the
single-system rate is measured: the compiled loop (``engine.run_flow``) on one core, over 40
of the sweep's own grid points and the same length, and the rate of that loop on every core at
once.  Five rounds, each measuring all three side by side (this shared machine drifts); per
round the sweep's firings per second (firings counted in the store) are compared with the
one-core rate × the number of workers, and the median over rounds is reported; the target is
≥ 70 %.  Prints one JSON document to stdout, notes to stderr.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

import huygens_sync as hs
from huygens_sync.system.reference import reference_clock
from huygens_sync.simulation.engine import run_flow
from huygens_sync.simulation.flow import make_flow
from huygens_sync.simulation.start import phase_start
from huygens_sync.sweep.runner import run_sweep
from huygens_sync.sweep.spec import sweep_from_dict

TARGET = 0.70
PAUSE = 10.0
"""Seconds of rest after all-core work, before a one-core measurement."""
FULL = {"masses": 40, "dampings": 25, "periods": 2000, "rounds": 5, "sample": 40}
QUICK = {"masses": 8, "dampings": 5, "periods": 500, "rounds": 2, "sample": 10}


def note(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def spec_for(size: dict):
    return sweep_from_dict({
        "preset": "table1-sluggish", "periods": size["periods"],
        "axis": [{"parameter": "support.mass", "values": {"start": 30.0, "stop": 300.0,
                                                          "num": size["masses"], "scale": "log"}},
                 {"parameter": "support.damping", "factor": {"start": 0.3, "stop": 3.0,
                                                              "num": size["dampings"], "scale": "log"}}]})


def kernel_rate(spec, points: int, repeats: int = 1) -> list[float]:
    """Firings per second of the compiled loop alone, one core, over ``points`` grid points of
    the sweep spread over the grid (the rate varies across it: a lighter support is a faster
    mode and so more steps per period).  One rate per repeat."""
    flat = np.linspace(0, spec.n_points - 1, points).round().astype(int)
    flows = []
    for index in flat:
        system = spec.system_at(np.unravel_index(index, spec.shape))
        assembled = hs.assemble(system)
        reference = reference_clock(system.reference_pendulum, system.gravity)
        flows.append((make_flow(assembled), phase_start(assembled, reference), reference, system.n_clocks))
    rates = []
    with threadpool_limits(limits=1, user_api="blas"):
        for flow, z0, reference, clocks in flows[:1]:                       # warm-up
            run_flow(flow, z0, 10 * reference.period, **_options(reference, clocks))
        for _ in range(repeats):
            firings, seconds = 0, 0.0
            for flow, z0, reference, clocks in flows:
                started = time.perf_counter()
                raw = run_flow(flow, z0, spec.periods * reference.period, **_options(reference, clocks))
                seconds += time.perf_counter() - started
                firings += int(raw.crossings.fired.sum())
            rates.append(firings / seconds)
    return rates


def _options(reference, clocks: int) -> dict:
    return dict(min_speed=np.zeros(clocks), window=1e-12 * reference.period, peak_from=np.inf,
                sample_times=np.empty(0), crossings_per_second=4.4 / reference.period)


def parallel_kernel_rate(spec, points: int, workers: int) -> float:
    """Firings per second of ``workers`` copies of that loop running at once on threads (it
    releases the GIL): the machine's real ceiling with every core busy."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(workers) as pool:
        return sum(pool.map(lambda _: kernel_rate(spec, points)[0], range(workers)))


def sweep_wall(spec, workers: int) -> tuple[float, int]:
    """Wall seconds of one whole run_sweep call into a fresh store, and the firings it stored."""
    with tempfile.TemporaryDirectory() as folder:
        store = Path(folder) / "bench.zarr"
        started = time.perf_counter()
        run_sweep(spec, store, workers=workers)
        wall = time.perf_counter() - started
        return wall, int(xr.open_zarr(store, chunks=None)["firings"].values.sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a ~25× smaller sweep, for a smoke run")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    size = QUICK if args.quick else FULL
    spec = spec_for(size)
    rounds = []
    for number in range(1, size["rounds"] + 1):
        # After all-core work this machine runs one loop slower for some seconds (seen with
        # any CPU-bound load): rest first, and take the best pass, so that a slow spell
        # never lowers the one-core rate and flatters the ratio.
        time.sleep(PAUSE)
        note(f"round {number}/{size['rounds']}: kernel on one core, {size['sample']} grid points × 3")
        single = max(kernel_rate(spec, size["sample"], 3))
        note(f"round {number}: {args.workers} kernels at once")
        parallel = parallel_kernel_rate(spec, size["sample"], args.workers)
        note(f"round {number}: sweep of {spec.n_points} points on {args.workers} workers")
        wall, firings = sweep_wall(spec, args.workers)
        rounds.append({"single_kernel": single, "parallel_kernel": parallel, "sweep_wall_seconds": wall,
                       "sweep_firings_per_second": firings / wall,
                       "efficiency": firings / wall / (single * args.workers)})

    def median(key: str) -> float:
        return statistics.median(r[key] for r in rounds)

    efficiency = median("efficiency")
    print(json.dumps({
        "benchmark": "huygens-sync sweep speed", "mode": "quick" if args.quick else "full",
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": {"cpu_count": os.cpu_count(), "load_average_end": list(os.getloadavg())},
        "sweep": {"points": spec.n_points, "periods_per_point": size["periods"], "workers": args.workers,
                  "firings": firings, "wall_seconds": median("sweep_wall_seconds"),
                  "firings_per_second": median("sweep_firings_per_second"),
                  "what": "whole run_sweep call: spec grid, analysis of every point, simulation, store writes"},
        "single_system_kernel": {"median": median("single_kernel"),
                                 "what": "engine.run_flow alone over a sample of the sweep's grid points, one core, "
                                         "firings/s (best of 3 passes per round)"},
        "parallel_kernel": {"median": median("parallel_kernel"),
                            "what": f"{args.workers} copies of run_flow at once on threads, total firings/s"},
        "efficiency": {"measured": efficiency, "threshold": TARGET, "met": efficiency >= TARGET,
                       "what": "per round, sweep firings/s over (one-core kernel firings/s × workers); median"},
        "efficiency_vs_parallel_kernel": {"measured": statistics.median(r["sweep_firings_per_second"] / r["parallel_kernel"]
                                                                        for r in rounds),
                                          "what": "per round, sweep firings/s over the all-cores kernel ceiling; median"},
        "rounds": rounds,
    }, indent=2))


if __name__ == "__main__":
    main()

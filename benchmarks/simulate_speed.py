"""How fast does the simulator fire escapements?  A benchmark script, not a test.

    python benchmarks/simulate_speed.py [--quick]

Prints one JSON document to stdout (progress notes go to stderr).  Everything is measured in
the same run, side by side, so that the ratios compare like with like on the same (possibly
shared and noisy) machine.  Each figure is the median over several repeats; the individual
repeats are reported too.  See benchmarks/README.md for what each figure means.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))          # the independent solve_ivp oracle

import numba  # noqa: E402
import scipy  # noqa: E402

import huygens_sync as hs  # noqa: E402
from huygens_sync.system.reference import reference_clock  # noqa: E402
from huygens_sync.simulation.engine import run_flow  # noqa: E402
from huygens_sync.simulation.flow import make_flow  # noqa: E402
from huygens_sync.simulation.run import COINCIDENCE  # noqa: E402
from huygens_sync.simulation.start import phase_start  # noqa: E402
from huygens_sync.system.assemble import assemble  # noqa: E402
from oracle import integrate  # noqa: E402

PRESETS = {"table1-sluggish": 1.0e6, "table2-sluggish": 5.0e5}
"""Preset (3-DOF, 5-DOF) → target firings per second of simulate() on one core."""

SOLVE_IVP_SPEEDUP_TARGET = 1000.0
ENSEMBLE_SPEEDUP_TARGET = 1.6

FULL = {"periods": 50_000, "repeats": 7, "oracle_firings": 300, "oracle_repeats": 3,
        "ensemble_members": 8, "ensemble_periods": 20_000, "ensemble_repeats": 5}
QUICK = {"periods": 5_000, "repeats": 3, "oracle_firings": 30, "oracle_repeats": 2,
         "ensemble_members": 8, "ensemble_periods": 2_000, "ensemble_repeats": 3}


def note(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def summary(rates: list[float], **extra) -> dict:
    return {"median": statistics.median(rates), "min": min(rates), "max": max(rates),
            "repeats": rates, **extra}


class Case:
    """One preset, with everything the measurements share."""

    def __init__(self, name: str):
        self.name = name
        self.system = hs.preset(name)
        self.assembled = assemble(self.system)
        self.reference = reference_clock(self.system.reference_pendulum, self.system.gravity)
        self.period = self.reference.period
        self.z0 = phase_start(self.assembled, self.reference)       # simulate()'s default start
        self.min_speed = np.array([c.escapement.min_speed for c in self.system.clocks])
        self.flow = make_flow(self.assembled)

    def simulate(self, periods: float) -> tuple[int, float, float]:
        """(firings, wall seconds of the whole simulate() call, seconds of its integration)."""
        started = time.perf_counter()
        run = hs.simulate(self.system, periods=periods)
        wall = time.perf_counter() - started
        return run.firings, wall, run.elapsed

    def kernel(self, periods: float) -> tuple[int, float]:
        """The compiled loop alone: no samples, no peaks, no diagnostics, one chunk."""
        t_end = periods * self.period
        started = time.perf_counter()
        raw = run_flow(self.flow, self.z0, t_end, min_speed=self.min_speed,
                       window=COINCIDENCE * self.period, peak_from=t_end, sample_times=np.empty(0),
                       crossings_per_second=2.2 * self.system.n_clocks / self.period)
        wall = time.perf_counter() - started
        return int(np.count_nonzero(raw.crossings.fired)), wall

    def oracle(self, periods: float) -> tuple[int, float, object]:
        started = time.perf_counter()
        run = integrate(self.assembled, self.z0, periods * self.period, min_speed=self.min_speed,
                        window=COINCIDENCE * self.period)
        wall = time.perf_counter() - started
        return int(np.count_nonzero(run.fired)), wall, run

    def ensemble_initials(self, members: int) -> list[np.ndarray]:
        """Member k: clock 1 at phase 0, the others spread around the cycle."""
        clocks = self.assembled.n_clocks
        return [phase_start(self.assembled, self.reference,
                            [0.0] + [7.0 + 360.0 * (k + j) / (members * clocks) for j in range(1, clocks)])
                for k in range(members)]

    def ensemble(self, initials, periods: float, workers: int) -> tuple[int, float]:
        started = time.perf_counter()
        runs = hs.simulate_ensemble(self.system, periods=periods, initials=initials, workers=workers)
        wall = time.perf_counter() - started
        return sum(r.firings for r in runs), wall


def one_core(case: Case, cfg: dict) -> dict:
    """simulate() and the bare kernel, interleaved repeat by repeat."""
    periods = cfg["periods"]
    sim_rates, sim_integration_rates, kernel_rates = [], [], []
    sim_firings = kernel_firings = 0
    for repeat in range(cfg["repeats"]):
        sim_firings, wall, integration = case.simulate(periods)
        sim_rates.append(sim_firings / wall)
        sim_integration_rates.append(sim_firings / integration)
        kernel_firings, wall_k = case.kernel(periods)
        kernel_rates.append(kernel_firings / wall_k)
        note(f"  {case.name} repeat {repeat + 1}/{cfg['repeats']}: simulate {sim_rates[-1]:.3g}/s "
             f"(wall {wall:.3f} s), kernel {kernel_rates[-1]:.3g}/s (wall {wall_k:.3f} s)")
    return {
        "simulate": summary(sim_rates, periods=periods, firings=sim_firings,
                            what="firings / wall-clock s of the whole hs.simulate() call "
                                 "(assembly, start, integration with records, diagnostics)"),
        "simulate_integration_only": summary(sim_integration_rates, periods=periods, firings=sim_firings,
                                             what="firings / Simulation.elapsed (the run_flow part "
                                                  "inside simulate(), with peaks and samples)"),
        "kernel": summary(kernel_rates, periods=periods, firings=kernel_firings,
                          what="firings / wall-clock s of engine.run_flow alone "
                               "(no samples, no peaks, no diagnostics)"),
    }


def versus_solve_ivp(case: Case, cfg: dict) -> dict:
    """oracle.integrate (solve_ivp DOP853, restarted at each firing) on a short run."""
    firings_per_period = 2 * case.system.n_clocks        # two crossings a swing per clock
    periods = cfg["oracle_firings"] / firings_per_period
    rates, firings, run = [], 0, None
    for repeat in range(cfg["oracle_repeats"]):
        firings, wall, run = case.oracle(periods)
        rates.append(firings / wall)
        note(f"  {case.name} solve_ivp repeat {repeat + 1}/{cfg['oracle_repeats']}: "
             f"{rates[-1]:.3g}/s ({firings} firings, {wall:.2f} s)")
    # The same short run by simulate(): the two must do the same work.
    short = hs.simulate(case.system, periods=periods)
    ours = short.crossings.time[short.crossings.fired]
    theirs = run.times[run.fired]
    same_count = len(ours) == len(theirs)
    agreement = {"periods": periods, "firings_simulate": int(len(ours)), "firings_solve_ivp": int(len(theirs)),
                 "same_firing_count": same_count,
                 "max_firing_time_difference_s": float(np.max(np.abs(ours - theirs))) if same_count and len(ours)
                 else None}
    return {"solve_ivp": summary(rates, periods=periods, firings=firings,
                                 what="firings / wall-clock s of tests/oracle.integrate "
                                      "(DOP853, rtol = atol = 1e-12, max_step 1/40 shortest period)"),
            "agreement": agreement}


def ensemble(case: Case, cfg: dict) -> dict:
    """simulate_ensemble on 1 and on 2 workers, interleaved repeat by repeat."""
    members, periods = cfg["ensemble_members"], cfg["ensemble_periods"]
    initials = case.ensemble_initials(members)
    workers = min(2, os.cpu_count() or 1)
    one, many = [], []
    firings = 0
    for repeat in range(cfg["ensemble_repeats"]):
        firings, wall1 = case.ensemble(initials, periods, 1)
        one.append(firings / wall1)
        firings, wall2 = case.ensemble(initials, periods, workers)
        many.append(firings / wall2)
        note(f"  {case.name} ensemble repeat {repeat + 1}/{cfg['ensemble_repeats']}: 1 worker "
             f"{one[-1]:.3g}/s ({wall1:.2f} s), {workers} workers {many[-1]:.3g}/s ({wall2:.2f} s)")
    ratios = [b / a for a, b in zip(one, many)]
    return {"members": members, "periods_per_member": periods, "firings_total": firings,
            "workers": workers,
            "one_worker": summary(one, what="total firings / wall-clock s, workers=1"),
            "many_workers": summary(many, what=f"total firings / wall-clock s, workers={workers}"),
            "speedup_per_repeat": ratios,
            "speedup": statistics.median(many) / statistics.median(one)}


def warm_up(case: Case) -> float:
    """Compile (or load from numba's cache) every code path, outside the timings."""
    started = time.perf_counter()
    case.simulate(200)
    case.kernel(200)
    case.oracle(2)
    case.ensemble(case.ensemble_initials(2), 50, 2)
    return time.perf_counter() - started


def machine() -> dict:
    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = None
    try:
        load = list(os.getloadavg())
    except OSError:
        load = None
    return {"cpu_count": os.cpu_count(), "usable_cpus": affinity, "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "huygens_sync": hs.__version__, "load_average_start": load}


def target(measured: float, threshold: float, what: str) -> dict:
    return {"what": what, "threshold": threshold, "measured": measured, "met": bool(measured >= threshold)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="about 10× less work, for a smoke run")
    args = parser.parse_args()
    cfg = QUICK if args.quick else FULL
    started = time.perf_counter()
    date = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    info = machine()
    note(f"simulate_speed: {'quick' if args.quick else 'full'} run on {info['cpu_count']} cpus")

    cases = {name: Case(name) for name in PRESETS}
    results: dict[str, dict] = {}
    for name, case in cases.items():
        note(f"{name}: warm-up")
        results[name] = {"dof": case.assembled.size, "clocks": case.system.n_clocks,
                         "warm_up_seconds": warm_up(case)}

    # One core: BLAS held to one thread, so nothing but the one calling thread computes.
    with threadpool_limits(limits=1, user_api="blas"):
        for name, case in cases.items():
            note(f"{name}: simulate and kernel, one core")
            results[name].update(one_core(case, cfg))
        for name, case in cases.items():
            note(f"{name}: solve_ivp oracle")
            results[name].update(versus_solve_ivp(case, cfg))
    for name, case in cases.items():
        note(f"{name}: ensemble")
        results[name]["ensemble"] = ensemble(case, cfg)

    targets = {}
    for name, case in cases.items():
        r = results[name]
        r["speedup_vs_solve_ivp"] = {
            "simulate": r["simulate"]["median"] / r["solve_ivp"]["median"],
            "kernel": r["kernel"]["median"] / r["solve_ivp"]["median"],
            "what": "ratio of median firing rates: simulate() (resp. the bare kernel) over solve_ivp",
        }
        dof = case.assembled.size
        targets[f"{name}.simulate_one_core"] = target(
            r["simulate"]["median"], PRESETS[name], f"simulate() firings/s on one core, {dof}-DOF")
        targets[f"{name}.speedup_vs_solve_ivp"] = target(
            r["speedup_vs_solve_ivp"]["simulate"], SOLVE_IVP_SPEEDUP_TARGET,
            "simulate() firing rate over the solve_ivp oracle's")
        targets[f"{name}.ensemble_speedup"] = target(
            r["ensemble"]["speedup"], ENSEMBLE_SPEEDUP_TARGET,
            f"simulate_ensemble firing rate, {r['ensemble']['workers']} workers over 1")

    try:
        info["load_average_end"] = list(os.getloadavg())
    except OSError:
        pass
    document = {
        "benchmark": "huygens-sync simulate speed",
        "mode": "quick" if args.quick else "full",
        "date": date,
        "machine": info,
        "settings": cfg,
        "statistic": "median over repeats (individual repeats listed)",
        "unit": "escapement firings per wall-clock second",
        "results": results,
        "targets": targets,
        "all_targets_met": all(t["met"] for t in targets.values()),
        "benchmark_seconds": time.perf_counter() - started,
    }
    json.dump(document, sys.stdout, indent=2)
    print()
    note(f"done in {document['benchmark_seconds']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``huygens-sync plot KIND`` and ``huygens-sync animate``: figures and animations to files.

Registered on the application of :mod:`._common`; the output format is chosen by the
output's suffix (PNG, SVG or PDF for figures; GIF, or MP4 where ffmpeg exists, for animations).
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._common import InvalidSystemError, _check_output, _fail, _positive_option, _system_from, _writing, app

FIGURE_SUFFIXES = (".png", ".svg", ".pdf")

MAX_SAMPLES = 200_000
"""Trajectory samples kept for a figure of a fresh run."""

PAPER_KINDS = {"fig3": "Fig. 3: fixed-pivot limit cycles", "fig4": "Fig. 4: modified velocity plane",
               "fig5": "Fig. 5: damped modal motions", "fig6": "Fig. 6: exact steady state vs constrained"}
RUN_KINDS = {"run": "overview of a run", "phase": "phase differences", "speeds": "post-firing speeds",
             "frequencies": "clock frequencies", "support": "support displacement",
             "phase-plane": "phase-plane projection of two coordinates"}
KINDS = {**PAPER_KINDS, **RUN_KINDS, "sweep": "synchronization maps of a sweep store"}


@app.command("plot")
def plot_command(
    kind: str = typer.Argument(..., metavar="KIND", help="One of: " + ", ".join(KINDS) + "."),
    system_file: Optional[Path] = typer.Argument(None, metavar="[SYSTEM]", help="System file (TOML, SI units)."),
    preset_name: Optional[str] = typer.Option(None, "--preset", "-p", help="Use a preset instead of a file."),
    input_file: Optional[Path] = typer.Option(None, "--input", "-i", metavar="FILE",
                                              help="A saved run (.nc, from simulate --out) or sweep store (.zarr)."),
    out: Path = typer.Option(..., "--out", "-o", metavar="FILE", help="Output figure: .png, .svg or .pdf."),
    periods: float = typer.Option(1000.0, "--periods", "-n", help="Run length when simulating, reference periods."),
    coordinates: str = typer.Option("x1,x2", "--coordinates", help="For phase-plane: two coordinate names."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar while simulating."),
) -> None:
    """Draw one figure: the paper's Figs. 3-6 for any system, a simulated run, or a sweep map."""
    if kind not in KINDS:
        _fail(f"KIND: must be one of {', '.join(KINDS)}, got {kind!r}")
    if out.suffix.lower() not in FIGURE_SUFFIXES:
        _fail(f"--out: the suffix chooses the format and must be one of {', '.join(FIGURE_SUFFIXES)}, got {out.name!r}")
    _check_output("--out", out)
    if input_file is not None and not input_file.exists():
        _fail(f"--input: {input_file} does not exist")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .._files import atomic_write

    if kind == "sweep":
        from ..plot.sweep_maps import plot_sweep_file

        if input_file is None:
            _fail("--input: plot sweep needs the sweep store (--input STORE.zarr)")
        try:
            with _writing("--out", out):
                plot_sweep_file(input_file, out)
        except InvalidSystemError as error:
            _fail(f"--input: {error.rule}" if error.path == "store" else str(error))
        typer.echo(f"wrote {out}")
        return
    if kind in PAPER_KINDS:
        fig, ax = plt.subplots(figsize=(7, 5))
        _paper_figure(kind, system_file, preset_name, ax)
    else:
        run = _run_for(system_file, preset_name, input_file, periods, quiet=quiet)
        from ..plot import runs

        if kind == "run":
            fig = runs.plot_run(run)
        else:
            fig, ax = plt.subplots(figsize=(8, 4.5))
            if kind == "phase-plane":
                pair = tuple(name.strip() for name in coordinates.split(","))
                if len(pair) != 2:
                    _fail(f"--coordinates: needs two names separated by a comma, got {coordinates!r}")
                try:
                    runs.plot_phase_plane(run, pair, ax=ax)
                except ValueError as error:
                    _fail(f"--coordinates: {error}")
            else:
                {"phase": runs.plot_phase_difference, "speeds": runs.plot_speeds,
                 "frequencies": runs.plot_frequencies, "support": runs.plot_support}[kind](run, ax=ax)
    with _writing("--out", out):
        atomic_write(out, lambda temporary: fig.savefig(temporary, dpi=120, bbox_inches="tight",
                                                        format=out.suffix.lower()[1:]))
    plt.close(fig)
    typer.echo(f"wrote {out}")


@app.command("animate", help=(
    "Animate the pendulums, cases and (magnified) support, with the phase difference.\n\n"
    "A long run is shown stroboscopically: the frames are just over a whole number of periods apart, so "
    "the pendulums seem to swing slowly while every frame still shows them all at one instant (the title "
    "says so, with the spacing)."))
def animate_command(
    system_file: Optional[Path] = typer.Argument(None, metavar="[SYSTEM]", help="System file (TOML, SI units)."),
    preset_name: Optional[str] = typer.Option(None, "--preset", "-p", help="Animate a preset instead."),
    input_file: Optional[Path] = typer.Option(None, "--input", "-i", metavar="RUN.nc",
                                              help="Animate a saved run (simulated with its whole trajectory)."),
    periods: float = typer.Option(300.0, "--periods", "-n", help="Run length, reference periods."),
    out: Path = typer.Option(..., "--out", "-o", metavar="FILE", help="run.gif, or run.mp4 where ffmpeg exists."),
    seconds: Optional[float] = typer.Option(None, "--seconds", help="Length of the animation (default ≤ 30 s)."),
    fps: float = typer.Option(25.0, "--fps", help="Frames per second."),
    swing: float = typer.Option(4.0, "--swing-magnification",
                                help="Draw the pendulum and case angles this many times larger (1 = true)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Animate the pendulums, cases and (magnified) support, with the phase difference."""
    from .._progress import ProgressBar

    if out.suffix.lower() not in (".gif", ".mp4"):
        _fail(f"--out: the suffix chooses the format and must be .gif or .mp4, got {out.name!r}")
    _check_output("--out", out)
    for name, value in (("--fps", fps), ("--seconds", seconds), ("--swing-magnification", swing)):
        if value is not None:
            _positive_option(name, value)
    run = _run_for(system_file, preset_name, input_file, periods, whole_trajectory=True, quiet=quiet)
    from ..plot.animation import animate

    try:
        with _writing("--out", out), ProgressBar("animating", enabled=not quiet) as bar:
            animate(run, out, fps=fps, seconds=seconds, swing_magnification=swing, progress=bar.callback)
    except ValueError as error:
        _fail(f"--out: {error}")
    typer.echo(f"wrote {out}")


def _paper_figure(kind, system_file, preset_name, ax) -> None:
    from ..plot import paper

    if kind == "fig3":
        system = None if system_file is None and preset_name is None else _system_from(system_file, preset_name)[0]
        paper.fig3_limit_cycles(system, ax=ax)
        return
    if system_file is None and preset_name is None:
        preset_name = "sliding-pivot"          # the paper's example for Figs. 4-6
    system, label = _system_from(system_file, preset_name)
    draw = {"fig4": paper.fig4_velocity_plane, "fig5": paper.fig5_damped_modes, "fig6": paper.fig6_steady_state}
    try:
        draw[kind](system, ax=ax)
    except InvalidSystemError as error:
        _fail(f"{label}: {error}")
    except ValueError as error:
        _fail(f"{label}: {error}")


def _run_for(system_file, preset_name, input_file, periods, *, whole_trajectory: bool = False,
             quiet: bool = False):
    """A saved run (--input) or a fresh simulation of the system named on the command line."""
    if input_file is not None:
        if system_file is not None or preset_name is not None:
            _fail("--input: give either a saved run or a system, not both")
        from ..simulation.dataset import RunFileError, read_run

        try:
            return read_run(input_file)
        except RunFileError as error:
            _fail(f"--input: {error}")
    from ..simulation.run import simulate

    from .._progress import ProgressBar

    system, label = _system_from(system_file, preset_name)
    # The whole run is sampled, at most MAX_SAMPLES states (fewer per period for long runs).
    rate = 20.0 if whole_trajectory else min(20.0, MAX_SAMPLES / periods) if periods > 0 else 20.0
    try:
        with ProgressBar(f"simulating {periods:g} periods", enabled=not quiet) as bar:
            return simulate(system, periods=periods, trajectory_periods=periods, samples_per_period=rate,
                            progress=bar.callback)
    except InvalidSystemError as error:
        _fail(f"{label}: {error}")

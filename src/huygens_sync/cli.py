"""The ``huygens-sync`` command: parse, call one function, print.

Bad input (a system file that breaks a rule, an unknown preset) ends with one line on stderr
naming the field and the rule, and exit status 2.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import NoReturn, Optional

import typer

from .analysis.analyze import analyze
from .analysis.predict import PredictionThresholds
from .report.text import format_analysis, format_comparisons, format_simulation
from .system.config import load_system, system_to_toml
from .system.params import InvalidSystemError, System, check_number
from .system.presets import preset, preset_description, preset_names

def _version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"huygens-sync {__version__}")
        raise typer.Exit()


app = typer.Typer(
    help="Do coupled escapement-driven pendulum clocks synchronize? Senator (2006) and beyond.",
    no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False,
)

EXIT_BAD_INPUT = 2


@app.callback()
def _main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")) -> None:
    """Do coupled escapement-driven pendulum clocks synchronize? Senator (2006) and beyond."""


def _fail(message: str) -> NoReturn:
    typer.echo(f"huygens-sync: error: {message}", err=True)
    raise typer.Exit(EXIT_BAD_INPUT)


def _positive_option(name: str, value: float) -> float:
    """A command-line number that must be finite and positive, or one line and status 2."""
    try:
        return check_number(name, value, minimum=0.0, strict=True)
    except InvalidSystemError as error:
        _fail(str(error))


def _system_from(system_file: Optional[Path], preset_name: Optional[str]) -> tuple[System, str]:
    """The system named on the command line, and a label for it."""
    if (system_file is None) == (preset_name is None):
        _fail("give either a SYSTEM file or --preset NAME (see 'huygens-sync presets')")
    try:
        if preset_name is not None:
            return preset(preset_name), f"preset {preset_name}"
        return load_system(system_file), str(system_file)
    except InvalidSystemError as error:
        _fail(f"{system_file}: {error}" if error.path else str(error))
    except ValueError as error:
        _fail(str(error))


@app.command("analyze")
def analyze_command(
    system_file: Optional[Path] = typer.Argument(None, metavar="[SYSTEM]", help="System file (TOML, SI units)."),
    preset_name: Optional[str] = typer.Option(None, "--preset", "-p", help="Analyze a preset instead."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of tables."),
    decay_ratio: float = typer.Option(PredictionThresholds.decay_ratio, min=0.0,
                                      help="Largest decay-rate ratio that favours a mode."),
    speed_ratio: float = typer.Option(PredictionThresholds.speed_ratio, min=0.0,
                                      help="Smallest constrained pendulum speed ratio that favours a mode."),
    restart_speed: float = typer.Option(PredictionThresholds.restart_speed, min=0.0,
                                        help="Constrained pendulum speed (units of v_P) below which a clock may stop."),
) -> None:
    """Modes, escapement kicks, decay rates, constrained limit cycles and the prediction."""
    system, label = _system_from(system_file, preset_name)
    thresholds = PredictionThresholds(decay_ratio=decay_ratio, speed_ratio=speed_ratio,
                                      restart_speed=restart_speed)
    try:
        result = analyze(system, thresholds=thresholds)
    except InvalidSystemError as error:
        _fail(f"{label}: {error}")
    if as_json:
        typer.echo(json.dumps(result.to_dict(), indent=2, ensure_ascii=False))
    else:
        typer.echo(format_analysis(result, label))


@app.command("simulate")
def simulate_command(
    system_file: Optional[Path] = typer.Argument(None, metavar="[SYSTEM]", help="System file (TOML, SI units)."),
    preset_name: Optional[str] = typer.Option(None, "--preset", "-p", help="Simulate a preset instead."),
    periods: float = typer.Option(1000.0, "--periods", "-n",
                                  help="Length of the run in reference periods."),
    as_json: bool = typer.Option(False, "--json", help="Print the JSON summary instead of tables."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="FILE.nc",
                                       help="Write the firing record and trajectory as netCDF."),
    start_mode: Optional[int] = typer.Option(None, "--start-mode", metavar="K",
                                             help="Start with velocities along undamped mode K (zero displacements)."),
    energy: float = typer.Option(1.0, "--energy",
                                 help="With --start-mode: energy per clock, in reference limit-cycle energies."),
    window_fraction: float = typer.Option(0.1, "--window-fraction",
                                          help="Final fraction of the run the diagnostics average over."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Simulate the full impulsive model exactly and say what happens: lock, phase, rate."""
    from ._progress import ProgressBar
    from .simulate.run import simulate, summary_json

    system, label = _system_from(system_file, preset_name)
    if out is not None and not out.parent.is_dir():
        _fail(f"--out: directory {out.parent} does not exist")
    try:
        with ProgressBar(f"simulating {periods:g} periods", enabled=not quiet) as bar:
            run = simulate(system, periods=periods, start_mode=start_mode, energy=energy,
                           window_fraction=window_fraction, progress=bar.callback)
    except InvalidSystemError as error:
        _fail(f"{label}: {error}")
    if out is not None:
        try:
            run.to_netcdf(out)
        except OSError as error:
            _fail(f"--out: cannot write {out}: {error.strerror or error}")
    typer.echo(summary_json(run) if as_json else format_simulation(run, label))
    if out is not None and not as_json:
        typer.echo(f"wrote {out}")


@app.command("presets")
def presets_command(
    show: Optional[str] = typer.Option(None, "--show", metavar="NAME",
                                       help="Print preset NAME as a system file to start from."),
) -> None:
    """List the paper's cases, or print one as a system file."""
    if show is not None:
        system, _ = _system_from(None, show)
        typer.echo(system_to_toml(system, description=preset_description(show)), nl=False)
        return
    width = max(len(name) for name in preset_names())
    for name in preset_names():
        typer.echo(f"{name:<{width}}  {preset_description(name)}")


DEFAULT_REPORT = Path("huygens-sync-report")


@app.command("reproduce")
def reproduce_command(
    out: Path = typer.Option(DEFAULT_REPORT, "--out", "-o", metavar="DIR",
                             help="Directory for report.md, figures/ and tables/."),
    tables: bool = typer.Option(False, "--tables", help="Also print every value of Tables 1-3 beside the paper."),
    report: bool = typer.Option(True, "--report/--no-report", help="Write the report (else only print)."),
    periods: float = typer.Option(3000.0, "--periods", "-n", help="Reference periods per simulated run."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress messages."),
) -> None:
    """Reproduce the paper: Tables 1-3 beside the printed values, its predictions beside exact
    simulations, and Figs. 3-6, written as a report with figures and CSV tables.

    Exits with status 1 if any table entry misses its printed precision (errata are marked).
    """
    from collections import Counter

    from .report.tables import all_comparisons
    from .report.text import format_theory_vs_simulation
    from .report.theory_vs_simulation import theory_vs_simulation

    _positive_option("--periods", periods)
    if report and out.exists() and not out.is_dir():
        _fail(f"--out: {out} exists and is not a directory")
    comparisons = all_comparisons()
    counts = Counter(c.status for c in comparisons)
    if tables:
        typer.echo(format_comparisons(comparisons) + "\n")
    else:
        typer.echo(f"Tables 1-3 and quoted figures: {len(comparisons)} printed values, {counts['ok']} reproduced "
                   f"to the printed precision, {counts['erratum']} errata of the paper, {counts['MISS']} missed "
                   f"(--tables lists them)\n")
    if report:
        from .report.report import write_report

        say = (lambda message: None) if quiet else (lambda message: typer.echo(f"  {message} …", err=True))
        try:
            written = write_report(out, periods=periods, progress=say)
        except OSError as error:
            _fail(f"--out: cannot write into {out}: {error.strerror or error}")
        typer.echo(format_theory_vs_simulation(written.rows))
        typer.echo(f"\nwrote {written.directory / 'report.md'} with {len(written.files) - 1} figures and tables "
                   f"in {written.directory}/figures and {written.directory}/tables")
    else:
        typer.echo(format_theory_vs_simulation(theory_vs_simulation(periods=periods)))
    if counts["MISS"]:
        raise typer.Exit(1)


from . import cli_figures, cli_sweep  # noqa: E402,F401  (register plot, animate and sweep on the app)


def main() -> int:
    """Console-script entry point: a usage error is one line on stderr too, with status 2."""
    try:
        code = app(prog_name="huygens-sync", standalone_mode=False)
    except (typer.Abort, KeyboardInterrupt):
        typer.echo("huygens-sync: interrupted", err=True)
        return 130
    except Exception as error:
        # click's (or typer's vendored click's) usage errors: the same across their versions
        if not (hasattr(error, "format_message") and hasattr(error, "exit_code")):
            raise
        if type(error).__name__ == "NoArgsIsHelpError":
            typer.echo(error.ctx.get_help())
            return 0
        typer.echo(f"huygens-sync: error: {error.format_message()}", err=True)
        return error.exit_code
    return code or 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

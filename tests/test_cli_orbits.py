"""``huygens-sync orbits`` and ``continue``: tables and JSON equal the library's own results,
the JSON keeps its contract and is strict JSON, bad input is one line with status 2.

Every command runs in-process through :func:`huygens_sync.cli.main`, with few phase guesses
and few continuation steps so that the file stays quick.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import sys
import types
from functools import lru_cache

import pytest

import huygens_sync as hs
from huygens_sync import _progress
from huygens_sync.cli import main
from huygens_sync.orbits.census import OUTCOMES
from huygens_sync.orbits.continuation import EVENT_KINDS
from huygens_sync.report.orbits_text import census_json
from huygens_sync.system.paths import parameter_paths, unknown_parameter
from test_cli import assert_one_line_error, run

STARTS = 4

ORBIT_KEYS = {"phase_difference_deg", "frequency_ratio", "period_s", "peak_speed_ratio", "multipliers",
              "spectral_radius", "neutral", "stable", "lock_time_periods", "basin_fraction"}
POINT_KEYS = {"value", "phase_difference_deg", "frequency_ratio", "spectral_radius", "stable"}
EVENT_KEYS = {"kind", "value", "phase_difference_deg"}

DETUNING = ("clock.1.pendulum.length", 0.25)
"""table1-sluggish's clock 1 lengthened by 0.8 %: both states go on, no event."""

MASS = ("support.mass", 75.0)
"""table1-identical's support mass 66 -> 75 kg: the unstable in-phase state's complex pair
enters the unit circle (a Neimark-Sacker event near 71.2 kg)."""


@lru_cache(maxsize=None)
def census(name: str, basins: int = 0):
    return hs.locked_states(hs.preset(name), starts=STARTS, basins=basins)


@lru_cache(maxsize=None)
def continuation(name: str, parameter: str, to: float, steps: int):
    return hs.continue_orbit(hs.preset(name), parameter, to, steps=steps, starts=STARTS)


def strict_json(text: str):
    """Parse as JSON, refusing NaN and ±Infinity (Python's json accepts them by default)."""
    def refuse(constant):
        raise ValueError(f"not strict JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def test_orbits_table_lists_every_state_beside_the_prediction(monkeypatch, capsys):
    code, out, err = run(monkeypatch, capsys, "orbits", "--preset", "table3-identical", "--starts", str(STARTS))
    assert code == 0 and err == ""
    expected = census("table3-identical")
    rows = [line.split() for line in out.splitlines()[3:3 + len(expected.orbits)]]
    assert len(rows) == len(expected.orbits)
    for row, orbit in zip(rows, expected.orbits):
        assert row[:4] == [orbit.label, f"{orbit.phase_difference_deg[0]:+.2f}", f"{orbit.frequency_ratio:.6f}",
                           f"{orbit.peak_speed_ratio[0]:.4f}"]
        assert row[6:8] == [f"{orbit.spectral_radius:.6f}", "yes" if orbit.stable else "no"]
    # an observed fact (README, theory beside simulation): these clocks lock in phase or in opposition
    assert {orbit.label for orbit in expected.stable} == {"in-phase", "anti-phase"}
    prediction = hs.analyze(hs.preset("table3-identical")).prediction
    assert f"Theory: {prediction.verdict.upper()}  (favoured mode {prediction.mode}, " \
           f"pendulums {prediction.pendulum_phase})" in out


def test_orbits_json_keeps_the_contract_and_equals_the_census(monkeypatch, capsys):
    code, out, err = run(monkeypatch, capsys, "orbits", "--preset", "table1-identical", "--starts", str(STARTS),
                         "--basins", "4", "--json")
    assert code == 0 and err == ""
    data = strict_json(out)
    expected = census("table1-identical", basins=4)
    assert data["schema_version"] == 1
    assert data["prediction"] == hs.analyze(hs.preset("table1-identical")).prediction.to_dict()
    assert data["orbits"] == json.loads(json.dumps(expected.to_dict()["orbits"]))
    dimension = 2 * hs.assemble(hs.preset("table1-identical")).size
    fractions = 0.0
    for orbit in data["orbits"]:
        assert ORBIT_KEYS <= set(orbit)
        moduli = [math.hypot(re, im) for re, im in orbit["multipliers"]]
        assert len(moduli) == dimension - 1 and moduli == sorted(moduli, reverse=True)
        assert orbit["neutral"] == 0 and orbit["spectral_radius"] == pytest.approx(moduli[0], rel=1e-12)
        assert orbit["stable"] == (orbit["spectral_radius"] < 1.0)
        assert (orbit["lock_time_periods"] is None) == (not orbit["stable"])
        assert (orbit["basin_fraction"] is None) == (not orbit["stable"])
        fractions += orbit["basin_fraction"] or 0.0
    # every basin start ends somewhere: the stable states' fractions and the others add up to 1
    assert fractions + sum(data["basins"][name] for name in OUTCOMES) == pytest.approx(1.0)


def test_orbits_json_has_no_nan_even_where_a_value_is_undefined():
    real = census("table1-sluggish")
    undefined = dataclasses.replace(real.orbits[0], peak_speed_ratio=(math.nan, 1.0))
    data = strict_json(census_json(dataclasses.replace(real, orbits=(undefined,)), None, "refused"))
    assert data["orbits"][0]["peak_speed_ratio"] == [None, 1.0]
    assert data["prediction"] is None and data["prediction_refused"] == "refused"


@pytest.mark.parametrize("as_json", [False, True], ids=["table", "json"])
def test_nothing_locked_is_said_honestly_with_status_0(monkeypatch, capsys, as_json):
    code, out, err = run(monkeypatch, capsys, "orbits", "--preset", "table3-sluggish", "--starts", str(STARTS),
                         *["--json"] * as_json)
    assert code == 0 and err == ""
    expected = census("table3-sluggish")
    assert expected.orbits == ()
    if as_json:
        data = strict_json(out)
        assert data["orbits"] == [] and data["evidence"] == expected.evidence()
    else:
        assert f"no locked state found ({expected.evidence()})" in out.splitlines()[0]


def test_a_refused_prediction_is_one_line_and_the_census_goes_on(monkeypatch, capsys):
    from huygens_sync.analysis import analyze as analyze_module

    def refuse(system, **options):
        raise hs.InvalidSystemError("damping", "the system is not oscillatory")

    monkeypatch.setattr(analyze_module, "analyze", refuse)
    code, out, err = run(monkeypatch, capsys, "orbits", "--preset", "table1-sluggish", "--starts", str(STARTS))
    assert code == 0 and err == ""
    assert "Theory: no prediction (damping: the system is not oscillatory)" in out.splitlines()
    assert out.count("anti-phase") == sum(o.label == "anti-phase" for o in census("table1-sluggish").orbits)


class Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize("quiet", [False, True], ids=["progress", "quiet"])
def test_basin_progress_goes_to_stderr_and_quiet_silences_it(monkeypatch, capsys, quiet):
    terminal = Terminal()
    monkeypatch.setattr(_progress, "DELAY", 0.0)
    monkeypatch.setattr(sys, "stderr", terminal)
    monkeypatch.setattr(sys, "argv", ["huygens-sync", "orbits", "--preset", "table1-identical", "--starts", "2",
                                      "--basins", "2", "--json", *["--quiet"] * quiet])
    assert main() == 0
    strict_json(capsys.readouterr().out)                 # stdout stays pure JSON
    assert ("simulating 2 basin starts" in terminal.getvalue()) != quiet
    assert ("2/2 starts" in terminal.getvalue()) != quiet


def test_continue_json_keeps_the_contract_and_equals_the_library(monkeypatch, capsys):
    parameter, to = DETUNING
    code, out, err = run(monkeypatch, capsys, "continue", "--preset", "table1-sluggish", "--parameter", parameter,
                         "--to", str(to), "--steps", "3", "--starts", str(STARTS), "--json")
    assert code == 0 and err == ""
    data = strict_json(out)
    expected = continuation("table1-sluggish", parameter, to, 3)
    assert data["schema_version"] == 1 and data["parameter"] == parameter
    assert data["branches"] == json.loads(json.dumps(expected.to_dict()["branches"]))
    start = parameter_paths(hs.preset("table1-sluggish"))[parameter][1]
    for branch in data["branches"]:
        assert all(POINT_KEYS <= set(point) for point in branch["points"])
        assert all(EVENT_KEYS <= set(event) and event["kind"] in EVENT_KINDS for event in branch["events"])
        assert branch["points"][0]["value"] == start and branch["points"][-1]["value"] == to


def test_continue_table_lists_branches_and_their_events(monkeypatch, capsys):
    parameter, to = MASS
    code, out, err = run(monkeypatch, capsys, "continue", "--preset", "table1-identical", "--parameter", parameter,
                         "--to", str(to), "--steps", "2", "--starts", str(STARTS))
    assert code == 0 and err == ""
    expected = continuation("table1-identical", parameter, to, 2)
    lines = out.splitlines()
    for number, branch in enumerate(expected.branches, start=1):
        row = lines[3 + number].split()
        first = branch.points[0].orbit
        assert row[:4] == [str(number), first.label, f"{first.phase_difference_deg[0]:+.2f}°",
                           "(stable)" if first.stable else "(unstable)"]
        assert row[4] == str(len(branch.points)) and branch.ended in lines[3 + number]
    events = [(n, e) for n, b in enumerate(expected.branches, start=1) for e in b.events]
    assert [e.kind for _, e in events] == ["neimark-sacker"]   # the in-phase pair enters the circle
    start = lines.index("Events")
    for line, (number, event) in zip(lines[start + 3:], events):
        assert line.split() == [str(number), event.kind, f"{event.value:.7g}",
                                f"{event.orbit.phase_difference_deg[0]:+.2f}"]


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_continue_plot_writes_the_diagram_in_the_suffix_format(monkeypatch, capsys, tmp_path, suffix, magic):
    from matplotlib.figure import Figure

    drawn = []

    def plot_bifurcation(result, fig=None):
        drawn.append(result)
        fig = Figure() if fig is None else fig
        fig.add_subplot().plot([p.value for p in result.branches[0].points], [0.0] * len(result.branches[0].points))
        return fig

    # plot/orbits.py is another change's; a stand-in with its signature checks the wiring
    monkeypatch.setitem(sys.modules, "huygens_sync.plot.orbits",
                        types.SimpleNamespace(plot_bifurcation=plot_bifurcation))
    parameter, to = DETUNING
    out_file = tmp_path / f"diagram{suffix}"
    code, out, err = run(monkeypatch, capsys, "continue", "--preset", "table1-sluggish", "--parameter", parameter,
                         "--to", str(to), "--steps", "3", "--starts", str(STARTS), "--plot", str(out_file))
    assert code == 0 and err == "" and out.splitlines()[-1] == f"wrote {out_file}"
    assert out_file.read_bytes().startswith(magic)
    assert [p.name for p in tmp_path.iterdir()] == [out_file.name]       # no temporary left behind
    assert drawn[0].to_dict() == continuation("table1-sluggish", parameter, to, 3).to_dict()


def test_continue_plot_without_the_plot_module_is_refused_before_any_work(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "huygens_sync.plot.orbits", None)      # import raises ImportError
    code, out, err = run(monkeypatch, capsys, "continue", "--preset", "table1-sluggish", "--parameter",
                         "support.mass", "--to", "70", "--plot", str(tmp_path / "d.png"))
    assert_one_line_error(code, out, err, "--plot", "huygens_sync.plot.orbits")
    assert list(tmp_path.iterdir()) == []


def test_an_unknown_parameter_is_the_paths_message_with_its_hint(monkeypatch, capsys):
    system = hs.preset("table1-identical")
    code, out, err = run(monkeypatch, capsys, "continue", "--preset", "table1-identical", "--parameter",
                         "support.mas", "--to", "70")
    message = unknown_parameter("support.mas", system, parameter_paths(system))
    assert "did you mean 'support.mass'" in message
    assert_one_line_error(code, out, err, f"--parameter support.mas: {message}")


CONTINUE = ["continue", "--preset", "table1-identical", "--parameter", "support.mass"]


@pytest.mark.parametrize("args, fragments", [
    (CONTINUE + ["--to", "66"], ["--to", "equals the current value of support.mass"]),
    (CONTINUE + ["--to", "-1"], ["--to", "gives an invalid system", "greater than 0"]),
    (CONTINUE + ["--to", "nan"], ["--to", "finite"]),
    (CONTINUE + ["--to", "inf"], ["--to", "finite"]),
    (CONTINUE + ["--to", "70", "--steps", "0"], ["--steps", "whole number"]),
    (CONTINUE + ["--to", "70", "--steps", "-3"], ["--steps", "whole number"]),
    (CONTINUE + ["--to", "70", "--steps", "nan"], ["--steps"]),
    (CONTINUE + ["--to", "70", "--steps", "inf"], ["--steps"]),
    (CONTINUE + ["--to", "70", "--plot", "diagram.jpg"], ["--plot", "suffix", "diagram.jpg"]),
    (CONTINUE + ["--to", "70", "--plot", "no-such-directory/diagram.png"], ["--plot", "does not exist"]),
    (["continue", "--preset", "fixed-pivot", "--parameter", "gravity", "--to", "9"], ["at least two clocks"]),
    (["orbits", "--preset", "fixed-pivot"], ["fixed-pivot", "at least two clocks"]),
    (["orbits", "--preset", "table1-identical", "--basins", "0"], ["--basins", "whole number"]),
    (["orbits", "--preset", "table1-identical", "--basins", "-2"], ["--basins", "whole number"]),
    (["orbits", "--preset", "table1-identical", "--basins", "nan"], ["--basins"]),
    (["orbits", "--preset", "table1-identical", "--basins", "inf"], ["--basins"]),
    (["orbits", "--preset", "table1-identical", "--starts", "0"], ["--starts", "whole number"]),
])
def test_bad_input_is_one_line_with_status_2(monkeypatch, capsys, tmp_path, args, fragments):
    monkeypatch.chdir(tmp_path)
    assert_one_line_error(*run(monkeypatch, capsys, *args), *fragments)
    assert list(tmp_path.iterdir()) == []                                  # nothing written


def test_continue_with_nothing_locked_says_so_with_status_0(monkeypatch, capsys):
    code, out, err = run(monkeypatch, capsys, "continue", "--preset", "table3-sluggish", "--parameter",
                         "support.mass", "--to", "1000", "--starts", str(STARTS), "--json")
    assert code == 0 and err == ""
    assert census("table3-sluggish").orbits == ()
    assert strict_json(out)["branches"] == []
    code, out, _ = run(monkeypatch, capsys, "continue", "--preset", "table3-sluggish", "--parameter",
                       "support.mass", "--to", "1000", "--starts", str(STARTS))
    assert code == 0 and out == "preset table3-sluggish: no locked state found to follow in support.mass\n"

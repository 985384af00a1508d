"""The ``huygens-sync`` command line: good paths print what they promise, bad input fails cleanly.

Bad input must end in one line on stderr that names the field and the rule, exit status 2,
no traceback and nothing on stdout.  Every bad system file of ``test_config.BAD_INPUTS`` is fed
to ``huygens-sync analyze`` in-process (through :func:`huygens_sync.cli.main`, the console
script's entry point); a few run as real subprocesses to check the installed entry point.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import huygens_sync as hs
from huygens_sync.cli import main
from test_config import BAD_IDS, BAD_INPUTS


def run(monkeypatch, capsys, *args: str) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["huygens-sync", *args])
    code = main()
    out, err = capsys.readouterr()
    return code, out, err


def run_process(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "huygens_sync.cli", *args],
                          capture_output=True, text=True, timeout=120)


def assert_one_line_error(code: int, out: str, err: str, *fragments: str) -> None:
    assert code == 2
    assert out == ""
    assert err.startswith("huygens-sync: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err, (fragment, err)


@pytest.mark.parametrize("bad", BAD_INPUTS, ids=BAD_IDS)
def test_bad_system_file_is_one_line_with_status_2(monkeypatch, capsys, tmp_path, bad):
    file = bad.write(tmp_path)
    code, out, err = run(monkeypatch, capsys, "analyze", str(file))
    assert_one_line_error(code, out, err, bad.path)


@pytest.mark.parametrize("args, fragment", [
    (["analyze", "--preset", "no-such-preset"], "no-such-preset"),
    (["analyze"], "either a SYSTEM file or --preset"),
    (["analyze", "x.toml", "--preset", "fixed-pivot"], "either a SYSTEM file or --preset"),
    (["analyze", "--preset", "fixed-pivot", "--decay-ratio", "-1"], "decay-ratio"),
    (["analyze", "--preset", "fixed-pivot", "--speed-ratio", "abc"], "speed-ratio"),
    (["analyze", "--bogus"], "--bogus"),
    (["presets", "--show", "nope"], "nope"),
    (["no-such-command"], "no-such-command"),
])
def test_usage_errors_are_one_line_with_status_2(monkeypatch, capsys, args, fragment):
    assert_one_line_error(*run(monkeypatch, capsys, *args), fragment)


def test_bad_file_through_the_real_entry_point(tmp_path):
    bad = next(b for b in BAD_INPUTS if b.id == "pendulum-mass-negative")
    result = run_process("analyze", str(bad.write(tmp_path)))
    assert_one_line_error(result.returncode, result.stdout, result.stderr, "clock.2.pendulum.mass",
                          "greater than 0")


def test_analyze_preset_json_matches_the_api(monkeypatch, capsys):
    code, out, err = run(monkeypatch, capsys, "analyze", "--preset", "table1-sluggish", "--json")
    assert code == 0 and err == ""
    expected = json.loads(json.dumps(hs.analyze(hs.preset("table1-sluggish")).to_dict()))
    assert json.loads(out) == expected


def test_analyze_file_gives_the_same_json_as_its_preset(monkeypatch, capsys, tmp_path):
    code, out, _ = run(monkeypatch, capsys, "presets", "--show", "table2-identical")
    assert code == 0
    file = tmp_path / "t2.toml"
    file.write_text(out, encoding="utf-8")
    from_file = json.loads(run(monkeypatch, capsys, "analyze", str(file), "--json")[1])
    from_preset = json.loads(run(monkeypatch, capsys, "analyze", "-p", "table2-identical", "--json")[1])
    assert from_file["prediction"] == from_preset["prediction"]
    assert from_file["modes"] == from_preset["modes"]


def test_analyze_tables_name_the_verdict(monkeypatch, capsys):
    code, out, _ = run(monkeypatch, capsys, "analyze", "--preset", "table3-identical")
    assert code == 0
    assert "no-synchronization" in out.lower()


def test_thresholds_change_the_verdict(monkeypatch, capsys):
    """A decay-ratio threshold below table1-sluggish's 0.467 leaves no favoured mode."""
    args = ["analyze", "--preset", "table1-sluggish", "--json"]
    default = json.loads(run(monkeypatch, capsys, *args)[1])["prediction"]
    strict = json.loads(run(monkeypatch, capsys, *args, "--decay-ratio", "0.3")[1])["prediction"]
    assert default["verdict"] == "synchronize"
    assert strict["verdict"] != "synchronize"


def test_presets_lists_every_preset(monkeypatch, capsys):
    code, out, _ = run(monkeypatch, capsys, "presets")
    assert code == 0
    assert [line.split()[0] for line in out.splitlines()] == list(hs.preset_names())


def test_version(monkeypatch, capsys):
    code, out, _ = run(monkeypatch, capsys, "--version")
    assert code == 0 and out.strip() == f"huygens-sync {hs.__version__}"


def test_reproduce_tables_passes_and_marks_errata():
    result = run_process("reproduce", "--tables")
    assert result.returncode == 0, result.stdout[-2000:]
    assert "errat" in result.stdout.lower()
    assert "MISS" not in result.stdout

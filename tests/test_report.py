"""The reproduce report: every promised file, written through the CLI with reduced lengths."""

from __future__ import annotations

import csv
import sys

from huygens_sync.cli import main
from huygens_sync.report.locked_states import CASES as LOCKED_CASES
from huygens_sync.report.report import BIFURCATION, TABLE_CASES
from huygens_sync.report.tables import all_comparisons
from huygens_sync.report.theory_vs_simulation import CASES, STARTS


def test_reproduce_writes_the_whole_report(monkeypatch, capsys, tmp_path):
    out = tmp_path / "report"
    monkeypatch.setattr(sys, "argv", ["huygens-sync", "reproduce", "--out", str(out), "--periods", "300", "-q"])
    assert main() == 0
    printed = capsys.readouterr().out
    assert f"wrote {out / 'report.md'}" in printed

    figures = ["fig3", "fig4", "fig5", "fig6", *(f"sync-{case}" for case in TABLE_CASES), BIFURCATION]
    for name in figures:
        png = out / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    report = (out / "report.md").read_text(encoding="utf-8")
    assert all(f"(figures/{name}.png)" in report for name in figures)

    with open(out / "tables" / "paper_values.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == len(all_comparisons())
    assert {row["status"] for row in rows} == {"ok", "erratum"}
    with open(out / "tables" / "theory_vs_simulation.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    two_clock_cases = [c for c in CASES if c != "sliding-pivot"]
    assert len(rows) == 1 + len(STARTS) * len(two_clock_cases)
    numeric = ["phase_difference_deg", "lock_time_periods", "rate_seconds_per_day", "steady_speed_1",
               "constrained_speed_1"]
    for row in rows:                     # numbers in numeric columns, empty where there is none
        for column in numeric:
            assert row[column] == "" or float(row[column]) == float(row[column]), (column, row[column])
        assert row["verdict_agrees"] in ("true", "false", "")
    assert all(rows[k]["steady_speed_2"] != "" for k in range(1, len(rows)))

    with open(out / "tables" / "locked_states.csv", newline="", encoding="utf-8") as handle:
        states = list(csv.DictReader(handle))
    assert {row["case"] for row in states} == set(LOCKED_CASES)
    assert "## Locked states" in report
    for row in states:
        assert row["stable"] in ("true", "false", "")
    assert [p.name for p in out.rglob(".*")] == []          # no temporary files left


def test_reproduce_refuses_a_file_as_directory(monkeypatch, capsys, tmp_path):
    target = tmp_path / "not-a-directory"
    target.write_text("x")
    monkeypatch.setattr(sys, "argv", ["huygens-sync", "reproduce", "--out", str(target)])
    assert main() == 2
    assert "--out" in capsys.readouterr().err

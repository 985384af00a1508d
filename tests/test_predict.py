"""The prediction of Secs. 5-7 for the paper's six table cases and its thresholds."""

import pytest

from huygens_sync import PredictionThresholds, analyze, preset

EXPECTED = {
    "table1-identical": ("synchronize", 2, "opposite"),
    "table1-sluggish": ("synchronize", 2, "opposite"),
    "table2-identical": ("synchronize", 4, "opposite"),
    "table2-sluggish": ("synchronize", 4, "opposite"),
}


@pytest.mark.parametrize("name", EXPECTED)
def test_synchronizing_cases(name):
    p = analyze(preset(name)).prediction
    assert (p.verdict, p.mode, p.pendulum_phase) == EXPECTED[name]
    assert "slower" in p.reason and "faster" in p.reason


def test_table1_sluggish_figures_of_the_contract():
    p = analyze(preset("table1-sluggish")).prediction
    assert p.decay_rate_ratio == pytest.approx(0.467, abs=5e-4)
    assert p.speed_ratio == pytest.approx(2.02, abs=5e-3)
    assert p.min_pendulum_speed == pytest.approx(0.772, abs=5e-4)


def test_table3_identical_does_not_synchronize():
    p = analyze(preset("table3-identical")).prediction
    assert p.verdict == "no-synchronization"
    assert "no clocklike mode decays markedly slower" in p.reason


def test_table3_sluggish_is_doubtful_and_names_the_restart_concern():
    p = analyze(preset("table3-sluggish")).prediction
    assert p.verdict in ("uncertain", "no-synchronization")
    assert p.min_pendulum_speed == pytest.approx(0.079, abs=5e-4)
    assert "restart" in p.reason


def test_one_clock_is_not_applicable():
    for name in ("fixed-pivot", "sliding-pivot"):
        assert analyze(preset(name)).prediction.verdict == "not-applicable"


def test_thresholds_decide():
    system = preset("table1-sluggish")
    strict_decay = analyze(system, thresholds=PredictionThresholds(decay_ratio=0.4)).prediction
    assert strict_decay.verdict == "uncertain" and "escapements favour" in strict_decay.reason
    strict_speed = analyze(system, thresholds=PredictionThresholds(speed_ratio=2.5)).prediction
    assert strict_speed.verdict == "uncertain" and "friction favours" in strict_speed.reason
    strict_restart = analyze(system, thresholds=PredictionThresholds(restart_speed=0.8)).prediction
    assert strict_restart.verdict == "uncertain" and "restart" in strict_restart.reason

"""A free support (stiffness 0: clocks on a rolling board) through the whole theory.

Its translation is a rigid-body mode of zero frequency.  It is not clocklike, no escapement
excites it (the impulses are internal, so momentum is kept), and the prediction must not
compare the clocklike modes with it.  The truths: a closed form for identical pendulums on a
free board, the fixed-support limit of a very heavy board, and an eigen-solution of the
first-order system done here with scipy.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from dataclasses import replace

import numpy as np
import numpy.polynomial.polynomial as poly
import pytest
import scipy.linalg

import huygens_sync as hs
from huygens_sync.sweep import VERDICTS, decode, run_sweep, sweep_from_dict
from test_cli import run

GRAVITY = 9.80665
PENDULUM = hs.Pendulum(mass=0.8, length=0.3, alpha=0.02, c_pivot=0.03, c_air=0.01, impulse=0.001)


def free(system: hs.System, **support) -> hs.System:
    return replace(system, support=replace(system.support, stiffness=0.0, **support))


def three_clocks() -> hs.System:
    """Three different clocks (no cases) on a free board."""
    sluggish, identical = hs.preset("table1-sluggish"), hs.preset("table1-identical")
    return free(replace(sluggish, clocks=(*sluggish.clocks, identical.clocks[0])))


def on_a_board(n_clocks: int, board_mass: float, board_damping: float, pendulum=PENDULUM) -> hs.System:
    return hs.System(clocks=(hs.Clock(pendulum=pendulum),) * n_clocks,
                     support=hs.Support(mass=board_mass, stiffness=0.0, damping=board_damping))


SYSTEMS = {name: lambda name=name: free(hs.preset(name)) for name in
           ("table1-identical", "table1-sluggish", "table2-identical", "table2-sluggish")}
SYSTEMS["three-clocks"] = three_clocks
SYSTEMS["frictionless-board"] = lambda: on_a_board(2, 5.0, 0.0, replace(PENDULUM, c_air=0.0))


def analyze_strictly(system: hs.System) -> hs.Analysis:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return hs.analyze(system)


def strict_json(text: str):
    def reject(constant):
        raise ValueError(f"invalid JSON constant {constant}")
    return json.loads(text, parse_constant=reject)


def sorted_decay_rates(system: hs.System) -> tuple[np.ndarray, np.ndarray]:
    """Decay rates and frequencies (ratios to the reference clock) of the oscillating modes, from
    the eigenvalues of ż = A z; the translation's λ = 0 and the board's real λ are left out."""
    a = hs.assemble(system)
    n = a.size
    state = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(a.mass, a.stiffness), -np.linalg.solve(a.mass, a.damping)]])
    lam = scipy.linalg.eigvals(state)
    upper = lam[lam.imag > 1e-6 * np.abs(lam).max()]   # a double λ = 0 splits by ~1e-8
    assert len(upper) == n - 1, "every mode but the rigid-body one oscillates"
    p = system.reference_pendulum
    order = np.argsort(-upper.real)
    return -upper.real[order] / p.decay_rate, upper.imag[order] / p.natural_frequency(GRAVITY)


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_analysis_is_finite_and_marks_the_rigid_body_mode(name):
    system = SYSTEMS[name]()
    result = analyze_strictly(system)
    modes, damped = result.modes, result.damped
    rigid = [k for k in range(result.assembled.size) if modes.rigid_body[k]]
    assert len(rigid) == 1
    (k,) = rigid
    assert not modes.clocklike[k] and modes.frequency_ratios[k] == 0.0 and modes.pendulum_phase[k] == "none"
    y = result.coordinates.index("y")
    np.testing.assert_allclose(np.delete(modes.vectors[:, k], y), 0.0, atol=1e-12)   # the board alone
    # no escapement kicks the translation: the impulses are internal, momentum is kept
    np.testing.assert_allclose(result.velocity_changes.single[:, k], 0.0, atol=1e-12)
    assert sum(modes.clocklike) == system.n_clocks
    assert np.isfinite(damped.decay_ratios).all() and np.isfinite(damped.frequency_ratios).all()
    p = result.prediction
    assert modes.clocklike[p.mode - 1]
    assert all(math.isfinite(v) for v in (p.decay_rate_ratio, p.speed_ratio, p.min_pendulum_speed))
    data = strict_json(json.dumps(result.to_dict()))
    assert [m["rigid_body"] for m in data["modes"]] == [j == k for j in range(result.assembled.size)]
    assert data["modes"][k]["clocklike"] is False


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_prediction_compares_the_clocklike_modes_of_an_independent_eigen_solution(name):
    """Every mode but the rigid-body one oscillates here, the slowest being clocklike, so the
    decay-rate ratio is the slowest decay rate over the next, of the eigenvalues of A."""
    system = SYSTEMS[name]()
    result = analyze_strictly(system)
    decay, frequency = sorted_decay_rates(system)
    assert abs(frequency[0] - 1) < 0.1
    assert result.prediction.decay_rate_ratio == pytest.approx(decay[0] / decay[1], rel=1e-9)
    clocklike = [k for k in range(result.assembled.size) if result.modes.clocklike[k]]
    for k in clocklike:
        assert np.min(np.abs(decay - result.damped.decay_ratios[k])) < 1e-9 * decay[0]


@pytest.mark.parametrize("n_clocks, board_mass, board_damping",
                         [(2, 20.0, 5.0), (3, 5.0, 0.5), (2, 1.0, 0.0), (2, 1e7, 5.0)])
def test_identical_pendulums_on_a_board_match_the_closed_form(n_clocks, board_mass, board_damping):
    """In phase, the board moves against the pendulums; its momentum balance removes ẏ:
    ω²/ω_n² = (1+α) / [(1+α) − Nm/(Nm + m_b)].  Out of phase the board stays at rest and each
    pendulum is a clock on a fixed pivot (decay ratio 1).  The damped in-phase mode and the
    board's velocity decay are the roots of det(λ²M + λC + K) = λ·cubic over (x, y)."""
    pend = PENDULUM
    result = analyze_strictly(on_a_board(n_clocks, board_mass, board_damping))
    modes, damped = result.modes, result.damped
    m, e, alpha, cp, ca, n = pend.mass, pend.length, pend.alpha, pend.c_pivot, pend.c_air, n_clocks
    in_phase = math.sqrt((1 + alpha) / ((1 + alpha) - n * m / (n * m + board_mass)))
    same = modes.pendulum_phase.index("same")
    rigid = modes.rigid_body.index(True)
    np.testing.assert_allclose(modes.frequency_ratios[same], in_phase, rtol=1e-10)
    others = [k for k in range(n + 1) if k not in (same, rigid)]
    np.testing.assert_allclose(modes.frequency_ratios[others], 1.0, rtol=1e-10)
    np.testing.assert_allclose(damped.decay_ratios[others], 1.0, rtol=1e-9)

    mass = [n * m * (1 + alpha), n * m, n * m + board_mass]        # (x, x), (x, y), (y, y)
    damping = [n * (cp + ca), n * ca, n * ca + board_damping]
    a, b, d = ([n * m * GRAVITY / e, damping[0], mass[0]], [0.0, damping[1], mass[1]], [0.0, damping[2], mass[2]])
    det = poly.polysub(poly.polymul(a, d), poly.polymul(b, b))
    assert det[0] == 0.0
    roots = poly.polyroots(det[1:])
    decay_pend = (cp + ca) / (2 * m * (1 + alpha))
    oscillating = roots[roots.imag > 0][0]
    real = roots[np.abs(roots.imag) == 0].real
    assert damped.decay_ratios[same] == pytest.approx(-oscillating.real / decay_pend, rel=1e-9)
    assert damped.decay_ratios[rigid] == pytest.approx(-real[0] / decay_pend, rel=1e-9, abs=1e-12)
    rates = sorted(damped.decay_ratios[k] for k in range(n + 1) if k != rigid)
    assert result.prediction.decay_rate_ratio == pytest.approx(rates[0] / rates[1], rel=1e-12)
    if board_mass > 1e6:                                   # the fixed-pivot limit
        np.testing.assert_allclose(modes.frequency_ratios[same], 1.0, atol=1e-6)
        assert damped.decay_ratios[same] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("name", ["table1-sluggish", "table2-sluggish"])
def test_a_very_heavy_free_board_is_the_fixed_support_limit(name):
    """m_b → ∞: the clocklike modes of the free board tend to those on a fixed support,
    the distance falling like 1/m_b."""
    fixed = analyze_strictly(replace(hs.preset(name), support=None))
    fixed_clocks = [k for k in range(fixed.assembled.size) if fixed.modes.clocklike[k]]

    def distance(board_mass: float) -> float:
        result = analyze_strictly(free(hs.preset(name), mass=board_mass))
        clocks = [k for k in range(result.assembled.size) if result.modes.clocklike[k]]
        return max(np.abs(np.sort(result.modes.frequency_ratios[clocks])
                          - np.sort(fixed.modes.frequency_ratios[fixed_clocks])).max(),
                   np.abs(np.sort(result.damped.decay_ratios[clocks])
                          - np.sort(fixed.damped.decay_ratios[fixed_clocks])).max())

    near, nearer = distance(1e5), distance(1e6)
    assert nearer < 1e-4 and nearer == pytest.approx(near / 10, rel=0.05)


def test_analyze_json_and_table_on_the_command_line(monkeypatch, capsys, tmp_path):
    file = tmp_path / "board.toml"
    file.write_text(hs.system_to_toml(three_clocks()), encoding="utf-8")
    code, out, err = run(monkeypatch, capsys, "analyze", str(file), "--json")
    assert code == 0 and err == ""
    data = strict_json(out)
    assert sum(m["rigid_body"] for m in data["modes"]) == 1
    assert data["prediction"] == strict_json(json.dumps(hs.analyze(three_clocks()).prediction.to_dict()))
    code, out, err = run(monkeypatch, capsys, "analyze", str(file))
    assert code == 0 and err == ""
    assert "free support" in out and "rigid body" in out and "Prediction:" in out
    assert not re.search(r"\b(-?inf|nan)\b", out, re.IGNORECASE), out


def test_a_sweep_down_to_a_free_support(tmp_path):
    """Every point of a sweep over support.stiffness down to 0 has a verdict, the single analysis's."""
    spec = sweep_from_dict({"preset": "table1-sluggish", "periods": 30,
                            "axis": [{"parameter": "support.stiffness", "factor": [0.0, 0.5, 1.0]}]})
    ds = run_sweep(spec, tmp_path / "stiffness.zarr", workers=1).load()
    assert ds.done.values.all()
    for i in range(3):
        prediction = hs.analyze(spec.system_at((i,))).prediction
        assert decode(ds, "verdict")[i] == prediction.verdict in VERDICTS
        assert float(ds.decay_rate_ratio[i]) == prediction.decay_rate_ratio
        assert int(ds.predicted_mode[i]) == prediction.mode


def test_fig5_of_a_frictionless_board_draws_finite_motions_of_two_clocklike_modes():
    """By default Fig. 5 pairs the favoured mode with the slowest other mode; on a frictionless
    board that is the rigid-body mode (decay 0), which has no damped motion to draw."""
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from huygens_sync.plot import paper

    analysis = analyze_strictly(SYSTEMS["frictionless-board"]())
    rigid = analysis.modes.rigid_body.index(True)
    assert analysis.damped.decay_ratios[rigid] == 0.0
    fig, ax = plt.subplots()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            paper.fig5_damped_modes(analysis, ax=ax)
        assert ax.lines and all(np.isfinite(line.get_xydata()).all() for line in ax.lines)
        with pytest.raises(ValueError, match="rigid-body mode of a frictionless support"):
            paper.fig5_damped_modes(analysis, modes=(rigid + 1, analysis.prediction.mode), ax=ax)
    finally:
        plt.close(fig)

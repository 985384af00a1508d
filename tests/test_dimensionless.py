"""The paper's dimensionless parameters ⇄ SI (Eqs. 3, 10, 18)."""

import math
from dataclasses import replace

import pytest
from hypothesis import assume, given, settings, strategies as st

from huygens_sync import CaseParameters, InvalidSystemError, PaperParameters, preset
from huygens_sync.system.presets import SLUGGISH_CASE, SLUGGISH_PENDULUM, TABLE2


def test_eq10_for_the_sliding_pivot_clock():
    """Compute Eq. (10) directly from the SI values of the preset."""
    s = preset("sliding-pivot")
    (clock,) = s.clocks
    p, sup, g = clock.pendulum, s.support, s.gravity
    omega_n = math.sqrt((p.mass * g / p.length) / (p.mass * (1 + p.alpha)))
    omega_decay = (p.c_pivot + p.c_air) / (2 * p.mass * (1 + p.alpha))
    assert omega_n == pytest.approx(2 * math.pi)                                  # 1 s period
    assert omega_decay / omega_n == pytest.approx(0.005)
    assert sup.mass / p.mass == pytest.approx(33)
    assert math.sqrt(sup.stiffness / (p.mass + sup.mass)) / omega_n == pytest.approx(0.7)
    assert (sup.damping + p.c_air) / (2 * (p.mass + sup.mass)) / omega_decay == pytest.approx(14)
    assert p.c_air / (p.c_air + p.c_pivot) == pytest.approx(0.5)


def test_eq18_for_the_case_model():
    s = preset("table2-identical")
    p, c, sup, g = s.clocks[0].pendulum, s.clocks[0].case, s.support, s.gravity
    omega_n = 2 * math.pi
    omega_decay = 0.005 * omega_n
    moving = 2 * p.mass + 2 * c.mass + sup.mass
    assert c.mass / p.mass == pytest.approx(85)
    assert c.offset == pytest.approx(p.length)
    assert math.sqrt((c.mass * g / c.length) / (c.mass * (1 + c.alpha))) == pytest.approx(0.5 * omega_n)
    assert math.sqrt(sup.stiffness / moving) == pytest.approx(0.4 * omega_n)
    assert (c.c_pivot + c.c_air) / (2 * c.mass * (1 + c.alpha)) == pytest.approx(10 * omega_decay)
    assert (2 * p.c_air + 2 * c.c_air + sup.damping) / (2 * moving) == pytest.approx(14 * omega_decay)
    assert sup.mass / (2 * p.mass) == pytest.approx(25)


def test_half_differences_make_clock_1_sluggish():
    one, two = (c.pendulum for c in preset("table1-sluggish").clocks)
    assert (one.length - two.length) / (one.length + two.length) == pytest.approx(0.008)
    assert (one.impulse - two.impulse) / (one.impulse + two.impulse) == pytest.approx(-0.12)
    assert one.natural_frequency(9.80665) < two.natural_frequency(9.80665)


def test_table3_keeps_support_spring_and_damper():
    t1, t3 = preset("table1-identical").support, preset("table3-identical").support
    assert t3.mass == pytest.approx(14 * t1.mass)
    assert (t3.stiffness, t3.damping) == (t1.stiffness, t1.damping)


@settings(max_examples=30, deadline=None)
@given(mu=st.floats(2, 500), alpha=st.floats(0, 0.3), f_sp=st.floats(0.05, 0.9), f_decay=st.floats(3, 40),
       f_air=st.floats(0.1, 0.9), sin_gamma=st.floats(1e-4, 0.05), eps=st.floats(-0.1, 0.1),
       with_case=st.booleans(), n=st.sampled_from([1, 2, 3]))
def test_round_trip(mu, alpha, f_sp, f_decay, f_air, sin_gamma, eps, with_case, n):
    case = CaseParameters(epsilon={"mass": -eps, "offset": eps} if n == 2 else {}) if with_case else None
    params = PaperParameters(n_clocks=n, mu=mu, alpha=alpha, f_sp=f_sp, f_decay=f_decay, f_air=f_air,
                             sin_gamma=sin_gamma, epsilon={"length": eps, "c_air": eps} if n == 2 else {},
                             case=case)
    try:
        system = params.to_system()
    except InvalidSystemError as error:   # the cases' air damping alone exceeds f_decay's budget
        assume(error.path != "f_decay")
        raise
    back = PaperParameters.from_system(system)
    _assert_close(params.to_dict(), back.to_dict())


def _assert_close(a, b):
    """Equal nested reports; an ε absent on one side counts as 0."""
    if isinstance(a, dict) or isinstance(b, dict):
        for key in set(a or {}) | set(b or {}):
            _assert_close((a or {}).get(key, 0.0), (b or {}).get(key, 0.0))
    elif a is None or b is None:
        assert a is b
    else:
        assert b == pytest.approx(a, rel=1e-9, abs=1e-12)


def test_table2_sluggish_case_half_differences_round_trip():
    back = PaperParameters.from_system(preset("table2-sluggish"))
    for name, eps in SLUGGISH_PENDULUM.items():
        assert back.epsilon[name] == pytest.approx(eps)
    for name, eps in SLUGGISH_CASE.items():
        assert back.case.epsilon[name] == pytest.approx(eps)
    assert back.mu == pytest.approx(TABLE2.mu)


def test_fixed_support_has_no_support_ratios():
    report = PaperParameters.from_system(preset("fixed-pivot")).to_dict()
    assert report["mu"] is None and report["f_sp"] is None and report["f_decay"] is None


def test_rules():
    with pytest.raises(InvalidSystemError, match="epsilon.*two clocks"):
        PaperParameters(n_clocks=3, epsilon={"length": 0.01})
    with pytest.raises(InvalidSystemError, match="epsilon.lenght"):
        PaperParameters(epsilon={"lenght": 0.01})
    with pytest.raises(InvalidSystemError, match="f_decay"):
        PaperParameters(f_decay=0.01).to_system()
    mixed = replace(preset("table2-identical"), clocks=(preset("table2-identical").clocks[0],
                                                       preset("table1-identical").clocks[0]))
    with pytest.raises(InvalidSystemError, match="some clocks have a case"):
        PaperParameters.from_system(mixed)

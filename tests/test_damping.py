"""Damped modes (Sec. 4.5): closed-form cases and an independent eigen-solution."""

import math

import numpy as np
import pytest
import scipy.linalg

from huygens_sync import assemble, preset
from huygens_sync.analysis.damping import damped_modes
from huygens_sync.analysis.modes import undamped_modes


def test_fixed_pivot_closed_form():
    """One pendulum: λ = -ω_decay ± i ω_nd, so the ratios are 1 and cos γ (Eq. 3)."""
    assembled = assemble(preset("fixed-pivot"))
    damped = damped_modes(assembled, undamped_modes(assembled))
    assert damped.decay_ratios[0] == pytest.approx(1.0, rel=1e-12)
    assert damped.frequency_ratios[0] == pytest.approx(math.sqrt(1 - 0.005**2), rel=1e-12)
    assert damped.coupling[0, 0] == pytest.approx(1.0, rel=1e-12)


def test_opposite_mode_of_identical_clocks_is_the_fixed_pivot_clock():
    """Sec. 5.3: with the support at rest each pendulum runs as on a fixed pivot."""
    assembled = assemble(preset("table1-identical"))
    damped = damped_modes(assembled, undamped_modes(assembled))
    assert damped.decay_ratios[1] == pytest.approx(1.0, rel=1e-9)
    assert damped.frequency_ratios[1] == pytest.approx(math.sqrt(1 - 0.005**2), rel=1e-9)
    np.testing.assert_allclose(damped.coupling[1, [0, 2]], 0.0, atol=1e-12)   # no linear coupling


@pytest.mark.parametrize("name", ["sliding-pivot", "table1-sluggish", "table2-sluggish", "table3-sluggish"])
def test_matches_generalized_eigenproblem(name):
    """The same eigenvalues from the symmetric pencil [[0, K], [K, C]] z = λ [[K, 0], [0, -M]] z."""
    assembled = assemble(preset(name))
    damped = damped_modes(assembled, undamped_modes(assembled))
    m, c, k = assembled.mass, assembled.damping, assembled.stiffness
    z = np.zeros_like(m)
    lam = scipy.linalg.eigvals(np.block([[z, k], [k, c]]), np.block([[k, z], [z, -m]]))
    p = assembled.reference
    found = sorted(zip(-lam.real / p.decay_rate, np.abs(lam.imag) / p.natural_frequency(assembled.gravity)))
    for decay, freq in zip(damped.decay_ratios, damped.frequency_ratios):
        assert any(math.isclose(decay, d, rel_tol=1e-7) and math.isclose(freq, f, rel_tol=1e-9) for d, f in found)
    # matched in order of the undamped frequencies, each close to it (light damping shifts them by ≲ 1 %)
    modes = undamped_modes(assembled)
    np.testing.assert_allclose(damped.frequency_ratios, modes.frequency_ratios, rtol=2e-2)
    # and, for the three-DOF models, near the uncoupled approximation diag(C_w) (Sec. 4.5);
    # in Table 2 the coupling through the heavily damped case modes is too strong for that.
    if not name.startswith("table2"):
        np.testing.assert_allclose(damped.decay_ratios, np.diag(damped.coupling), rtol=0.1)

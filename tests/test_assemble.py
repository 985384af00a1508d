"""Tests of :func:`huygens_sync.system.assemble.assemble` against independent truths.

Three kinds of truth are used, none of which re-uses the assembler's own construction
(row vectors ``a``, ``b`` and outer products):

1. An independent Lagrangian written in this file body by body from the *exact, nonlinear*
   geometry of Fig. 1 (support, pivoted case, pendulum hanging at an offset below the case
   pivot).  M and C come from exact polarization of the kinetic energy T(q̇) and Rayleigh
   function R(q̇), with the bodies' velocities obtained by central differences of their
   nonlinear positions; K is the finite-difference Hessian at q = 0 of the exact potential
   energy (heights written with 1 − cos).
2. The paper's explicit matrices: Eqs. (1)/(4) (fixed pivot), Eq. (11) with μ, α, f_air,
   f_decay, f_sp computed from the SI parameters by Eq. (10), Eq. (15), and Eqs. (16)-(17)
   with the errata of the paper notes (m_jj gains m_i α_i s², s = e_i/e_j;
   c_j3 = c_air i · r + c_air j).
3. Hypothesis properties on random valid systems: definiteness, modal orthogonality,
   momentum conservation under an escapement impulse, the fixed-support limit (Eq. 1) and
   the heavy, stiff support limit.

Coordinates: the package orders ``x1 … xN, u<k> (clocks with a case), y``; the paper orders
``{x1, y, x3}`` (Eq. 15) and ``{x1, u2, y, u4, x5}`` (Eq. 16).  Permutations below map one
to the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from huygens_sync.analysis.modes import undamped_modes
from huygens_sync.system.assemble import assemble
from huygens_sync.system.params import (
    STANDARD_GRAVITY,
    Case,
    Clock,
    InvalidSystemError,
    Pendulum,
    Support,
    System,
)
from huygens_sync.system.presets import preset, preset_names

# --------------------------------------------------------------------------------------
# 1. An independent Lagrangian from the exact geometry
# --------------------------------------------------------------------------------------

VELOCITY_STEP = 1e-6
"""Central-difference step (in coordinate units × |q̇|) for body velocities at q = 0."""

HESSIAN_STEP = 1e-5
"""Central-difference step (m) for the Hessian of the exact potential energy at q = 0."""


def expected_coordinates(system: System) -> tuple[str, ...]:
    """The documented coordinate order: ``x1…xN``, ``u<k>`` for clocks with a case, ``y``."""
    names = [f"x{k}" for k in range(1, system.n_clocks + 1)]
    names += [f"u{k}" for k, c in enumerate(system.clocks, start=1) if c.case is not None]
    if system.support is not None:
        names.append("y")
    return tuple(names)


def one_minus_cos(angle: float) -> float:
    """1 − cos θ computed without cancellation, as 2 sin²(θ/2)."""
    return 2.0 * math.sin(0.5 * angle) ** 2


@dataclass
class Body:
    """One rigid body's state at a configuration q (exact, nonlinear geometry).

    Attributes
    ----------
    mass, inertia : float
        kg and kg·m² (about the mass centre).
    horizontal, height : float
        Position of the mass centre, m (height measured upward from the support pivot).
    angle : float
        Absolute rotation, rad.
    """

    mass: float
    inertia: float
    horizontal: float
    height: float
    angle: float


def _values(system: System, q: np.ndarray) -> dict[str, float]:
    """Coordinate values by name (absent ones, e.g. y on a fixed support, are zero)."""
    values = dict(zip(expected_coordinates(system), q))
    values.setdefault("y", 0.0)
    return values


def configuration(system: System, q: np.ndarray) -> dict:
    """Exact positions of everything at coordinates q, written body by body.

    Geometry (Fig. 1): the support translates by y; case k is pivoted on the support at
    height 0 and turned by θ_c = u_k/e_case, so its mass centre is at
    (y + e_case sin θ_c, −e_case cos θ_c); the pendulum pivot sits on the case centre
    line at depth o below the case pivot; the pendulum turns by the absolute angle
    φ = x_k/e + θ_c and its mass centre lies e further along it.  A clock without a
    case has θ_c = 0 and o = 0 (the pendulum pivot rides on the support).

    Returns
    -------
    dict with keys
        ``bodies`` : list of Body (support, cases, pendulums),
        ``potential`` : float, exact gravity + spring energy relative to q = 0 (J),
        ``pendulum_relative`` : per clock, horizontal position of the pendulum mass centre
        relative to the case point level with it on the case centre line,
        ``case_relative`` : per clock with a case, horizontal position of the case mass
        centre relative to the support,
        ``support`` : the support's horizontal position.
    """
    v = _values(system, q)
    g = system.gravity
    y = v["y"]
    bodies: list[Body] = []
    potential = 0.0
    pendulum_relative, case_relative = [], []
    if system.support is not None:
        bodies.append(Body(system.support.mass, 0.0, y, 0.0, 0.0))
        potential += 0.5 * system.support.stiffness * y**2
    for k, clock in enumerate(system.clocks, start=1):
        p, c = clock.pendulum, clock.case
        if c is None:
            theta_c, offset = 0.0, 0.0
        else:
            theta_c, offset = v[f"u{k}"] / c.length, c.offset
            case_x = y + c.length * math.sin(theta_c)
            bodies.append(Body(c.mass, c.mass * c.alpha * c.length**2,
                               case_x, -c.length * math.cos(theta_c), theta_c))
            potential += c.mass * g * c.length * one_minus_cos(theta_c)
            case_relative.append(case_x - y)
        phi = v[f"x{k}"] / p.length + theta_c
        pivot_x, pivot_z = y + offset * math.sin(theta_c), -offset * math.cos(theta_c)
        bob_x = pivot_x + p.length * math.sin(phi)
        bob_z = pivot_z - p.length * math.cos(phi)
        bodies.append(Body(p.mass, p.mass * p.alpha * p.length**2, bob_x, bob_z, phi))
        potential += p.mass * g * (offset * one_minus_cos(theta_c) + p.length * one_minus_cos(phi))
        # The case point on the centre line at the depth of the pendulum mass centre.
        level_point_x = y + (offset + p.length) * math.sin(theta_c)
        pendulum_relative.append(bob_x - level_point_x)
    return {"bodies": bodies, "potential": potential, "support": y,
            "pendulum_relative": pendulum_relative, "case_relative": case_relative}


def rates(system: System, qdot: np.ndarray) -> dict:
    """Time derivatives at q = 0 of everything in :func:`configuration`, for velocity q̇.

    Each is a central difference of the exact position along q̇:
    (f(h q̇) − f(−h q̇)) / 2h.
    """
    h = VELOCITY_STEP
    plus = configuration(system, h * qdot)
    minus = configuration(system, -h * qdot)

    def d(a, b):
        return (a - b) / (2.0 * h)

    bodies = [(bp.mass, bp.inertia, d(bp.horizontal, bm.horizontal), d(bp.height, bm.height),
               d(bp.angle, bm.angle)) for bp, bm in zip(plus["bodies"], minus["bodies"])]
    return {
        "bodies": bodies,
        "support": d(plus["support"], minus["support"]),
        "pendulum_relative": [d(a, b) for a, b in zip(plus["pendulum_relative"], minus["pendulum_relative"])],
        "case_relative": [d(a, b) for a, b in zip(plus["case_relative"], minus["case_relative"])],
    }


def kinetic_energy(system: System, qdot: np.ndarray) -> float:
    """T = Σ ½ m (ẋ_G² + ż_G²) + ½ J ω² over the support, cases and pendulums."""
    return sum(0.5 * m * (vx**2 + vz**2) + 0.5 * j * w**2
               for m, j, vx, vz, w in rates(system, qdot)["bodies"])


def rayleigh(system: System, qdot: np.ndarray) -> float:
    """R = ½ Σ c (velocity)² over all dampers.

    Pendulum pivot damper on the pendulum's velocity relative to the case (ẋ); pendulum and
    case air dampers on the absolute horizontal velocities of their mass centres; case pivot
    damper on the case mass centre's velocity relative to the support (u̇); support damper
    on ẏ.
    """
    r = rates(system, qdot)
    total = 0.0
    if system.support is not None:
        total += 0.5 * system.support.damping * r["support"] ** 2
    bodies = iter(r["bodies"][1:] if system.support is not None else r["bodies"])
    cases = iter(r["case_relative"])
    for clock, rel in zip(system.clocks, r["pendulum_relative"]):
        if clock.case is not None:
            _, _, case_vx, _, _ = next(bodies)
            total += 0.5 * clock.case.c_air * case_vx**2 + 0.5 * clock.case.c_pivot * next(cases) ** 2
        _, _, bob_vx, _, _ = next(bodies)
        total += 0.5 * clock.pendulum.c_air * bob_vx**2 + 0.5 * clock.pendulum.c_pivot * rel**2
    return total


def polarize(quadratic, n: int) -> np.ndarray:
    """The symmetric matrix A of a quadratic form Q(v) = ½ vᵀAv, by exact polarization.

    A_ii = 2 Q(e_i) and A_ij = Q(e_i + e_j) − Q(e_i) − Q(e_j).
    """
    eye = np.eye(n)
    diag = [quadratic(eye[i]) for i in range(n)]
    a = np.empty((n, n))
    for i in range(n):
        a[i, i] = 2.0 * diag[i]
        for j in range(i + 1, n):
            a[i, j] = a[j, i] = quadratic(eye[i] + eye[j]) - diag[i] - diag[j]
    return a


def hessian_at_zero(function, n: int, step: float) -> np.ndarray:
    """Central-difference Hessian of ``function`` at the origin of R^n."""
    eye = np.eye(n) * step
    out = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            out[i, j] = out[j, i] = (function(eye[i] + eye[j]) - function(eye[i] - eye[j])
                                     - function(-eye[i] + eye[j]) + function(-eye[i] - eye[j])
                                     ) / (4.0 * step**2)
    return out


def lagrangian_matrices(system: System) -> dict[str, np.ndarray]:
    """M, C, K, the momentum row and the escapement impulses from the exact geometry.

    The momentum row p gives the total horizontal momentum p·q̇ = Σ m ẋ_G.  The generalized
    impulse of escapement k is the virtual work of ±I acting horizontally on the pendulum
    mass centre and on the case point level with it: I ∂(x_G − x_level)/∂q.
    """
    n = len(expected_coordinates(system))
    eye = np.eye(n)
    momentum = np.array([sum(m * vx for m, _, vx, _, _ in rates(system, eye[i])["bodies"])
                         for i in range(n)])
    impulses = np.array([[clock.pendulum.impulse * rates(system, eye[i])["pendulum_relative"][k]
                          for i in range(n)] for k, clock in enumerate(system.clocks)])
    return {
        "mass": polarize(lambda v: kinetic_energy(system, v), n),
        "damping": polarize(lambda v: rayleigh(system, v), n),
        "stiffness": hessian_at_zero(lambda q: configuration(system, q)["potential"], n, HESSIAN_STEP),
        "momentum": momentum,
        "impulses": impulses,
    }


def assert_matrix_close(actual: np.ndarray, expected: np.ndarray, rtol: float = 1e-6,
                        what: str = "") -> None:
    """Element-wise comparison with an absolute floor relative to the largest entry."""
    scale = max(np.abs(expected).max(), 1e-300)
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale, err_msg=what)


def assert_matches_lagrangian(system: System) -> None:
    """assemble(system) agrees with the independent Lagrangian in every array."""
    a = assemble(system)
    truth = lagrangian_matrices(system)
    assert a.coordinates == expected_coordinates(system)
    assert_matrix_close(a.mass, truth["mass"], what="M")
    assert_matrix_close(a.damping, truth["damping"], what="C")
    assert_matrix_close(a.stiffness, truth["stiffness"], what="K")
    assert_matrix_close(a.momentum, truth["momentum"], what="momentum")
    assert_matrix_close(a.impulses, truth["impulses"], what="impulses")
    assert a.moving_support == (system.support is not None)
    assert a.pendulum_index == tuple(range(system.n_clocks))


def test_lagrangian_helper_reproduces_a_textbook_pendulum():
    """Sanity of the independent model itself: one fixed-pivot pendulum, by hand."""
    p = Pendulum(mass=2.0, length=0.5, alpha=0.2, c_pivot=0.1, c_air=0.3, impulse=1e-3)
    truth = lagrangian_matrices(System(clocks=(Clock(p),)))
    assert truth["mass"][0, 0] == pytest.approx(2.0 * 1.2, rel=1e-9)
    assert truth["damping"][0, 0] == pytest.approx(0.4, rel=1e-9)
    assert truth["stiffness"][0, 0] == pytest.approx(2.0 * STANDARD_GRAVITY / 0.5, rel=1e-7)
    assert truth["impulses"][0, 0] == pytest.approx(1e-3, rel=1e-9)


@pytest.mark.parametrize("name", preset_names())
def test_presets_match_independent_lagrangian(name):
    assert_matches_lagrangian(preset(name))


def test_mixed_system_with_and_without_cases_on_fixed_support_matches_lagrangian():
    """Three distinct clocks, the middle one without a case, on a fixed support."""
    clocks = (
        Clock(Pendulum(1.3, 0.3, 0.05, 0.02, 0.03, 1e-3),
              Case(40.0, 0.8, 0.3, 1.0, 2.0, 0.2)),
        Clock(Pendulum(0.7, 0.9, 0.2, 0.01, 0.0, 2e-3)),
        Clock(Pendulum(2.0, 0.5, 0.0, 0.0, 0.05, 5e-4),
              Case(120.0, 1.7, 0.6, 3.0, 0.5, 0.0)),
    )
    assert_matches_lagrangian(System(clocks=clocks))


# --------------------------------------------------------------------------------------
# 2. The paper's explicit formulas
# --------------------------------------------------------------------------------------

def average(values) -> float:
    """Arithmetic mean (the paper's non-subscripted average parameters)."""
    values = list(values)
    return sum(values) / len(values)


def reference_scales(system: System) -> tuple[float, float, float, float]:
    """m(1+α), c_pivot + c_air, mg/e and I of the average pendulum (Secs. 3, 5.1)."""
    ps = [c.pendulum for c in system.clocks]
    m, alpha, e = (average(getattr(p, f) for p in ps) for f in ("mass", "alpha", "length"))
    c = average(p.c_pivot + p.c_air for p in ps)
    return m * (1 + alpha), c, m * system.gravity / e, average(p.impulse for p in ps)


def permuted(a, order: list[int]) -> tuple[np.ndarray, ...]:
    """The assembled M, C, K (dimensionless) and impulses reordered to the paper's order."""
    mx, cx, kx, qx = a.dimensionless()
    ix = np.ix_(order, order)
    return mx[ix], cx[ix], kx[ix], qx[:, order]


def test_eq1_and_eq4_fixed_pivot_preset_is_all_ones():
    """Eq. (4): for the fixed-pivot clock M_x, C_x, K_x and q_x are 1 × 1 ones; Eq. (1) in SI."""
    system = preset("fixed-pivot")
    p = system.clocks[0].pendulum
    a = assemble(system)
    assert a.coordinates == ("x1",)
    for matrix in a.dimensionless():
        np.testing.assert_allclose(matrix, [[1.0]], rtol=1e-12)
    np.testing.assert_allclose(a.mass, [[p.mass * (1 + p.alpha)]], rtol=1e-12)
    np.testing.assert_allclose(a.damping, [[p.c_pivot + p.c_air]], rtol=1e-12)
    np.testing.assert_allclose(a.stiffness, [[p.mass * system.gravity / p.length]], rtol=1e-12)
    np.testing.assert_allclose(a.impulses, [[p.impulse]], rtol=1e-12)


def eq10_parameters(system: System) -> dict[str, float]:
    """μ, α, f_sp, f_decay, f_air of Eq. (10) from a one-clock sliding-pivot system's SI data."""
    p, s, g = system.clocks[0].pendulum, system.support, system.gravity
    omega_n_pend = math.sqrt((p.mass * g / p.length) / (p.mass * (1 + p.alpha)))
    omega_decay_pend = (p.c_pivot + p.c_air) / (2 * p.mass * (1 + p.alpha))
    omega_n_sup = math.sqrt(s.stiffness / (p.mass + s.mass))
    omega_decay_sup = (s.damping + p.c_air) / (2 * (p.mass + s.mass))
    return {"mu": s.mass / p.mass, "alpha": p.alpha,
            "f_sp": omega_n_sup / omega_n_pend, "f_decay": omega_decay_sup / omega_decay_pend,
            "f_air": p.c_air / (p.c_air + p.c_pivot)}


def test_sliding_pivot_preset_has_section_4_2_parameters():
    """μ = 33, α = 0.01, f_sp = 0.7, f_decay = 14, f_air = 0.5 (Sec. 4.2, via Eq. 10)."""
    got = eq10_parameters(preset("sliding-pivot"))
    expected = {"mu": 33.0, "alpha": 0.01, "f_sp": 0.7, "f_decay": 14.0, "f_air": 0.5}
    for key, value in expected.items():
        assert got[key] == pytest.approx(value, rel=1e-12), key


def test_eq11_sliding_pivot_matrices():
    """Eq. (11) written out with μ, α, f_air, f_decay, f_sp from the SI parameters."""
    system = preset("sliding-pivot")
    q = eq10_parameters(system)
    mu, alpha, f_sp, f_decay, f_air = (q[k] for k in ("mu", "alpha", "f_sp", "f_decay", "f_air"))
    ratio = (1 + mu) / (1 + alpha)
    m_x = [[1, 1 / (1 + alpha)], [1 / (1 + alpha), ratio]]
    c_x = [[1, f_air], [f_air, ratio * f_decay]]
    k_x = [[1, 0], [0, ratio * f_sp**2]]
    a = assemble(system)
    assert a.coordinates == ("x1", "y")
    mx, cx, kx, qx = a.dimensionless()
    np.testing.assert_allclose(mx, m_x, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(cx, c_x, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(kx, k_x, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(qx, [[1.0, 0.0]], rtol=1e-12, atol=1e-14)


EQ15_ORDER = [0, 2, 1]
"""Package (x1, x2, y) indices of the paper's {x1, y, x3}."""


@pytest.mark.parametrize("name", ["table1-identical", "table1-sluggish",
                                  "table3-identical", "table3-sluggish"])
def test_eq15_two_clocks_on_sliding_support(name):
    """Eq. (15) written out from the per-clock SI parameters (clock 3 = our clock 2)."""
    system = preset(name)
    p1, p3 = (c.pendulum for c in system.clocks)
    s, g = system.support, system.gravity
    mass_scale, damping_scale, stiffness_scale, impulse_scale = reference_scales(system)
    m_x = np.array([[p1.mass * (1 + p1.alpha), p1.mass, 0],
                    [p1.mass, p1.mass + s.mass + p3.mass, p3.mass],
                    [0, p3.mass, p3.mass * (1 + p3.alpha)]]) / mass_scale
    c_x = np.array([[p1.c_pivot + p1.c_air, p1.c_air, 0],
                    [p1.c_air, p1.c_air + s.damping + p3.c_air, p3.c_air],
                    [0, p3.c_air, p3.c_pivot + p3.c_air]]) / damping_scale
    k_x = np.diag([p1.mass * g / p1.length, s.stiffness, p3.mass * g / p3.length]) / stiffness_scale
    q_x = np.array([[p1.impulse, 0, 0], [0, 0, p3.impulse]]) / impulse_scale
    a = assemble(system)
    assert a.coordinates == ("x1", "x2", "y")
    mx, cx, kx, qx = permuted(a, EQ15_ORDER)
    for got, want, what in ((mx, m_x, "M_x"), (cx, c_x, "C_x"), (kx, k_x, "K_x"), (qx, q_x, "q_x")):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14, err_msg=what)


def test_table1_sluggish_is_not_identical():
    """Guard: the sluggish preset really has different clocks (else Eq. 15 tests less)."""
    p1, p3 = (c.pendulum for c in preset("table1-sluggish").clocks)
    for field in ("mass", "length", "alpha", "c_pivot", "c_air", "impulse"):
        assert getattr(p1, field) != getattr(p3, field), field


EQ16_ORDER = [0, 2, 4, 3, 1]
"""Package (x1, x2, u1, u2, y) indices of the paper's {x1, u2, y, u4, x5}."""


def eq16_17_matrices(system: System) -> tuple[np.ndarray, ...]:
    """Eqs. (16)-(17) in the paper's order {x1, u2, y, u4, x5}, with the notes' errata.

    Pendulum i hangs in case j: (i, j) = (1, 2) is our clock 1, (5, 4) our clock 2.
    r = (o_j + e_i)/e_j, s = e_i/e_j; m_jj gains m_i α_i s² and c_j3 = c_air i r + c_air j.
    """
    s_, g = system.support, system.gravity
    m, c, k = (np.zeros((5, 5)) for _ in range(3))
    q = np.zeros((2, 5))
    y = 2
    for clock_number, (i, j) in enumerate([(0, 1), (4, 3)]):
        pend, case = system.clocks[clock_number].pendulum, system.clocks[clock_number].case
        r = (case.offset + pend.length) / case.length
        s = pend.length / case.length
        m[i, i] = pend.mass * (1 + pend.alpha)
        m[i, j] = m[j, i] = pend.mass * (r + pend.alpha * s)
        m[j, j] = case.mass * (1 + case.alpha) + pend.mass * r**2 + pend.mass * pend.alpha * s**2
        m[j, y] = m[y, j] = pend.mass * r + case.mass
        m[i, y] = m[y, i] = pend.mass
        k[i, i] = pend.mass * g / pend.length
        k[i, j] = k[j, i] = pend.mass * g / case.length
        k[j, j] = (pend.mass * g / case.length) * r + case.mass * g / case.length
        c[i, i] = pend.c_pivot + pend.c_air
        c[i, j] = c[j, i] = pend.c_air * r
        c[j, j] = pend.c_air * r**2 + case.c_pivot + case.c_air
        c[j, y] = c[y, j] = pend.c_air * r + case.c_air          # erratum: + c_air j
        c[i, y] = c[y, i] = pend.c_air
        q[clock_number, i] = pend.impulse
    (p1, c2), (p5, c4) = ((cl.pendulum, cl.case) for cl in system.clocks)
    m[y, y] = p1.mass + c2.mass + s_.mass + c4.mass + p5.mass
    c[y, y] = p1.c_air + c2.c_air + s_.damping + c4.c_air + p5.c_air
    k[y, y] = s_.stiffness
    mass_scale, damping_scale, stiffness_scale, impulse_scale = reference_scales(system)
    return m / mass_scale, c / damping_scale, k / stiffness_scale, q / impulse_scale


@pytest.mark.parametrize("name", ["table2-identical", "table2-sluggish"])
def test_eq16_17_five_dof_suspended_cases(name):
    """Eqs. (16)-(17) with the errata, permuted from {x1, u2, y, u4, x5} to our order."""
    system = preset(name)
    a = assemble(system)
    assert a.coordinates == ("x1", "x2", "u1", "u2", "y")
    got = permuted(a, EQ16_ORDER)
    for g_, w, what in zip(got, eq16_17_matrices(system), ("M_x", "C_x", "K_x", "q_x")):
        np.testing.assert_allclose(g_, w, rtol=1e-12, atol=1e-14, err_msg=what)


def test_eq17_errata_are_what_distinguishes_the_assembled_matrices():
    """The printed Eq. (17) (m_i α_i e_i/e_j in m_jj; c_j3 without c_air j) is *not* what
    a correct derivation gives for table2-sluggish: the errata tests above can fail."""
    system = preset("table2-sluggish")
    mx, cx, _, _ = permuted(assemble(system), EQ16_ORDER)
    pend, case = system.clocks[0].pendulum, system.clocks[0].case
    mass_scale, damping_scale, _, _ = reference_scales(system)
    r = (case.offset + pend.length) / case.length
    s = pend.length / case.length
    printed_m22 = (case.mass * (1 + case.alpha) + pend.mass * r**2 + pend.mass * pend.alpha * s) / mass_scale
    printed_c23 = pend.c_air * r / damping_scale
    assert not np.isclose(mx[1, 1], printed_m22, rtol=1e-9, atol=0)
    assert not np.isclose(cx[1, 2], printed_c23, rtol=1e-3, atol=0)


# --------------------------------------------------------------------------------------
# 3. Properties of random valid systems
# --------------------------------------------------------------------------------------

@st.composite
def pendulums(draw) -> Pendulum:
    """A physically sensible pendulum: light damping (damping ratio 1e-4 … 0.1)."""
    mass = draw(st.floats(0.05, 20.0))
    length = draw(st.floats(0.05, 2.0))
    alpha = draw(st.floats(0.0, 1.0))
    zeta = draw(st.floats(1e-4, 0.1))
    f_air = draw(st.floats(0.0, 1.0))
    omega_n = math.sqrt(STANDARD_GRAVITY / (length * (1 + alpha)))
    c_total = zeta * 2 * mass * (1 + alpha) * omega_n
    return Pendulum(mass=mass, length=length, alpha=alpha, c_pivot=(1 - f_air) * c_total,
                    c_air=f_air * c_total, impulse=draw(st.floats(1e-5, 1e-2)))


cases = st.builds(Case, mass=st.floats(0.5, 500.0), length=st.floats(0.05, 3.0),
                  alpha=st.floats(0.0, 1.0), c_pivot=st.floats(0.0, 10.0),
                  c_air=st.floats(0.0, 10.0), offset=st.floats(0.0, 1.5))
supports = st.builds(Support, mass=st.floats(0.5, 2000.0), stiffness=st.floats(0.0, 1e5),
                     damping=st.floats(0.0, 200.0))


def clocks(with_cases: bool = True) -> st.SearchStrategy[Clock]:
    """A clock, with a case (sometimes) when ``with_cases``."""
    case = st.one_of(st.none(), cases) if with_cases else st.none()
    return st.builds(Clock, pendulum=pendulums(), case=case)


@st.composite
def systems(draw, *, with_cases: bool = True, moving: bool | None = None,
            support=supports) -> System:
    """1–4 clocks (sometimes all identical, to exercise degenerate modes) on a support.

    ``moving``: True for a sliding support, False for a fixed one, None for either.
    """
    n = draw(st.integers(1, 4))
    if draw(st.booleans()):
        clock_list = [draw(clocks(with_cases))] * n
    else:
        clock_list = [draw(clocks(with_cases)) for _ in range(n)]
    if moving is None:
        moving = draw(st.booleans())
    chosen = draw(support) if moving else None
    try:
        return System(clocks=tuple(clock_list), support=chosen)
    except InvalidSystemError:
        assume(False)


PROPERTY_SETTINGS = settings(max_examples=40, deadline=None,
                             suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@PROPERTY_SETTINGS
@given(systems())
def test_random_systems_match_independent_lagrangian(system):
    assert_matches_lagrangian(system)


def min_eigenvalue_ratio(matrix: np.ndarray) -> float:
    """Smallest eigenvalue over the largest |eigenvalue| of a symmetric matrix."""
    eigenvalues = np.linalg.eigvalsh(matrix)
    return eigenvalues.min() / max(np.abs(eigenvalues).max(), 1e-300)


@PROPERTY_SETTINGS
@given(systems())
def test_mass_positive_definite_damping_and_stiffness_semidefinite(system):
    a = assemble(system)
    for matrix in (a.mass, a.damping, a.stiffness):
        np.testing.assert_allclose(matrix, matrix.T, rtol=0, atol=1e-12 * np.abs(matrix).max())
    np.linalg.cholesky(a.mass)  # raises unless positive definite
    assert min_eigenvalue_ratio(a.mass) > 0
    assert min_eigenvalue_ratio(a.damping) > -1e-10
    assert min_eigenvalue_ratio(a.stiffness) > -1e-10


@PROPERTY_SETTINGS
@given(systems())
def test_undamped_modes_are_mass_and_stiffness_orthogonal(system):
    """Xᵀ M_x X = I, Xᵀ K_x X = diag(ω²/ω_n pend²) and K_x X = M_x X diag(ω²) (Eqs. 12-13)."""
    a = assemble(system)
    modes = undamped_modes(a)
    mx, _, kx, _ = a.dimensionless()
    x = modes.vectors
    lam = modes.frequency_ratios**2
    n = a.size
    assert x.shape == (n, n) and len(modes.clocklike) == n
    assert sum(modes.clocklike) == system.n_clocks
    assert np.all(np.diff(modes.frequency_ratios) >= -1e-12 * max(modes.frequency_ratios.max(), 1))
    k_scale = np.abs(x.T @ kx @ x).max()
    np.testing.assert_allclose(x.T @ mx @ x, np.eye(n), atol=1e-7)
    np.testing.assert_allclose(x.T @ kx @ x, np.diag(lam), atol=1e-7 * max(k_scale, 1.0))
    np.testing.assert_allclose(kx @ x, mx @ x * lam, atol=1e-7 * max(np.abs(kx).max(), np.abs(mx).max()))


def independent_momentum(system: System, qdot: np.ndarray) -> float:
    """Total horizontal momentum Σ m ẋ_G over support, cases and pendulums."""
    return sum(m * vx for m, _, vx, _, _ in rates(system, qdot)["bodies"])


@PROPERTY_SETTINGS
@given(systems(moving=True))
def test_escapement_impulse_conserves_momentum_on_a_moving_support(system):
    """An internal escapement impulse cannot change the total horizontal momentum."""
    a = assemble(system)
    for k in range(system.n_clocks):
        dq = np.linalg.solve(a.mass, a.impulses[k])
        pendulum_kick = system.clocks[k].pendulum.mass * abs(dq[a.pendulum_index[k]])
        assert pendulum_kick > 0
        assert abs(independent_momentum(system, dq)) <= 1e-8 * pendulum_kick
        # The pendulum moves in the impulse's direction relative to its case.
        assert dq[a.pendulum_index[k]] > 0


@settings(max_examples=20, deadline=None)
@given(systems(with_cases=False, moving=False))
def test_escapement_impulse_changes_momentum_on_a_fixed_support(system):
    """Control for the test above: a fixed pivot takes up an impulsive reaction.

    (Only for pendulums hung straight from the support: in a case, the reaction may fall on
    the case's centre of percussion, where its pivot takes up nothing, e.g. a point-mass case
    of the pendulum's length with zero offset.)"""
    a = assemble(system)
    for k in range(system.n_clocks):
        dq = np.linalg.solve(a.mass, a.impulses[k])
        assert abs(independent_momentum(system, dq)) > 1e-6 * system.clocks[k].pendulum.impulse


@PROPERTY_SETTINGS
@given(systems(with_cases=False, moving=False))
def test_fixed_support_without_cases_is_eq1_for_each_clock(system):
    """Fixed support, no cases: diagonal blocks m(1+α), c_pivot + c_air, mg/e, I (Eqs. 1-2)."""
    a = assemble(system)
    ps = [c.pendulum for c in system.clocks]
    g = system.gravity
    assert a.coordinates == tuple(f"x{k}" for k in range(1, len(ps) + 1))
    np.testing.assert_allclose(a.mass, np.diag([p.mass * (1 + p.alpha) for p in ps]), rtol=1e-12, atol=0)
    np.testing.assert_allclose(a.damping, np.diag([p.c_pivot + p.c_air for p in ps]), rtol=1e-12, atol=0)
    np.testing.assert_allclose(a.stiffness, np.diag([p.mass * g / p.length for p in ps]), rtol=1e-12, atol=0)
    np.testing.assert_allclose(a.impulses, np.diag([p.impulse for p in ps]), rtol=1e-12, atol=0)


HEAVY_SUPPORT_MASS = 1e9
"""kg: a support so heavy that the pendulums cannot move it."""

SUPPORT_FREQUENCY_FACTOR = 100.0
"""ω_n sup / max ω_n pendulum for the heavy, stiff support."""


@PROPERTY_SETTINGS
@given(systems(with_cases=False, moving=False), st.floats(0.0, 1e3))
def test_heavy_stiff_support_recovers_fixed_pivot_frequencies(fixed, support_damping):
    """Clocklike frequencies → √(g/(e(1+α))) of each pendulum as the support becomes rigid."""
    g = fixed.gravity
    own = sorted(math.sqrt(g / (c.pendulum.length * (1 + c.pendulum.alpha))) for c in fixed.clocks)
    stiffness = HEAVY_SUPPORT_MASS * (SUPPORT_FREQUENCY_FACTOR * max(own)) ** 2
    system = System(clocks=fixed.clocks, gravity=g,
                    support=Support(HEAVY_SUPPORT_MASS, stiffness, support_damping))
    modes = undamped_modes(assemble(system))
    ps = [c.pendulum for c in system.clocks]
    omega_ref = math.sqrt(g / (average(p.length for p in ps) * (1 + average(p.alpha for p in ps))))
    clocklike = sorted(omega_ref * f for f, is_clock in zip(modes.frequency_ratios, modes.clocklike)
                       if is_clock)
    np.testing.assert_allclose(clocklike, own, rtol=1e-6)
    # The remaining mode is the support's, far above the pendulums.
    support_mode = [omega_ref * f for f, c in zip(modes.frequency_ratios, modes.clocklike) if not c]
    assert len(support_mode) == 1 and support_mode[0] > 50 * max(own)

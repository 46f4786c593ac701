"""The dynamics and geometry against an independent numpy implementation
of the paper's equations (eq. 4, 5, 11)."""

import numpy as np
import pytest

import arslrm_rs as ar

TOL = 1e-9


# --- Independent implementation -------------------------------------------------


def ref_mass_matrix(p: ar.Params, q):
    """Eq. (4): A(q) with theta = q5 + q7."""
    m = p.m_a + p.m_b + p.m_e
    xi1 = p.m_e + p.lambda_b * p.m_b
    xi2 = p.m_e + p.lambda_b**2 * p.m_b
    th = q[2] + q[3]
    a = -p.l_b * xi1 * np.sin(th)
    b = -p.l_b * xi1 * np.cos(th)
    j = p.i_b + p.l_b**2 * xi2
    return np.array(
        [
            [m, 0.0, a, a],
            [0.0, m, b, b],
            [a, b, p.i_a + j, j],
            [a, b, j, j],
        ]
    )


def ref_forcing(p: ar.Params, q, u, f3, t2, t7):
    """Eq. (5): B(q, u, F3, T2, T7)."""
    m = p.m_a + p.m_b + p.m_e
    k = p.l_b * (p.m_e + p.lambda_b * p.m_b)
    th = q[2] + q[3]
    w = u[2] + u[3]
    return np.array(
        [
            f3 * np.sin(q[2]) + k * np.cos(th) * w**2,
            f3 * np.cos(q[2]) - m * p.g - k * np.sin(th) * w**2,
            t2 + k * p.g * np.cos(th),
            t7 + k * p.g * np.cos(th),
        ]
    )


def jacobian_mass_matrix(p: ar.Params, q):
    """A(q) from first principles: sum of m J^T J of the three point masses
    plus the two rotational inertias (a check of eq. 4 itself)."""
    th = q[2] + q[3]
    s, c = np.sin(th), np.cos(th)

    def point(dist):
        # Position (q1 + dist cos th, q3 - dist sin th): Jacobian w.r.t. (q1, q3, q5, q7).
        return np.array([[1.0, 0.0, -dist * s, -dist * s], [0.0, 1.0, -dist * c, -dist * c]])

    ja, jb, je = point(0.0), point(p.lambda_b * p.l_b), point(p.l_b)
    a = p.m_a * ja.T @ ja + p.m_b * jb.T @ jb + p.m_e * je.T @ je
    e5 = np.array([0.0, 0.0, 1.0, 0.0])
    eth = np.array([0.0, 0.0, 1.0, 1.0])
    return a + p.i_a * np.outer(e5, e5) + p.i_b * np.outer(eth, eth)


def ref_rotors(p: ar.Params, q):
    """Eq. (11)."""
    s5, c5 = np.sin(q[2]), np.cos(q[2])
    left = (q[0] - p.d1 * c5 + p.d3 * s5, q[1] + p.d1 * s5 + p.d3 * c5)
    right = (q[0] + p.d1 * c5 + p.d3 * s5, q[1] - p.d1 * s5 + p.d3 * c5)
    return left, right


# --- Fixtures ---------------------------------------------------------------------


def random_states(n=50, seed=1234):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = rng.uniform([-5, -5, -3.2, -6.3], [5, 5, 3.2, 6.3])
        u = rng.uniform(-3, 3, size=4)
        f3, t2, t7 = rng.uniform(30, 80), rng.uniform(-5, 5), rng.uniform(-3, 3)
        yield q, u, f3, t2, t7


PARAMS = [
    ar.Params(),
    ar.Params(m_a=3.2, i_a=0.05, m_b=0.7, lambda_b=0.3, i_b=0.04, m_e=0.2, l_b=1.6, g=9.7),
]


@pytest.mark.parametrize("p", PARAMS)
def test_mass_matrix_matches_eq4(p):
    model = ar.Model(p)
    for q, *_ in random_states():
        a = model.mass_matrix(q)
        assert a.shape == (4, 4) and a.dtype == np.float64
        np.testing.assert_allclose(a, ref_mass_matrix(p, q), rtol=TOL, atol=TOL)
        np.testing.assert_allclose(a, jacobian_mass_matrix(p, q), rtol=TOL, atol=TOL)


@pytest.mark.parametrize("p", PARAMS)
def test_forcing_matches_eq5(p):
    model = ar.Model(p)
    for q, u, f3, t2, t7 in random_states():
        b = model.forcing(q, u, f3, t2, t7)
        assert b.shape == (4,)
        np.testing.assert_allclose(b, ref_forcing(p, q, u, f3, t2, t7), rtol=TOL, atol=TOL)


@pytest.mark.parametrize("p", PARAMS)
def test_accelerations_solve_the_linear_system(p):
    model = ar.Model(p)
    for q, u, f3, t2, t7 in random_states():
        expect = np.linalg.solve(ref_mass_matrix(p, q), ref_forcing(p, q, u, f3, t2, t7))
        got = model.accelerations(q, u, f3, t2, t7)
        assert got.shape == (4,)
        np.testing.assert_allclose(got, expect, rtol=TOL, atol=TOL)


def test_energy_pieces():
    p = ar.Params()
    model = ar.Model(p)
    m = p.total_mass()
    for q, u, *_ in random_states(20):
        ke = 0.5 * u @ ref_mass_matrix(p, q) @ u
        pe = p.g * (m * q[1] - p.l_b * p.xi1() * np.sin(q[2] + q[3]))
        assert model.kinetic_energy(q, u) == pytest.approx(ke, rel=TOL, abs=TOL)
        assert model.potential_energy(q) == pytest.approx(pe, rel=TOL, abs=TOL)
        assert model.energy(q, u) == pytest.approx(ke + pe, rel=TOL, abs=TOL)


def test_energy_is_conserved_over_2s_of_zero_input_rk4():
    model = ar.Model()
    q = np.array([0.0, 10.0, 0.3, 1.0])
    u = np.array([0.5, 1.0, 2.0, -3.0])
    e0 = model.energy(q, u)
    worst = 0.0
    for _ in range(2000):
        q, u = model.step(q, u, 0.0, 0.0, 0.0, 1e-3)
        worst = max(worst, abs(model.energy(q, u) - e0) / abs(e0))
    assert worst < 1e-6
    # It did move: a real test, not a standstill.
    assert q[1] < 0.0


def test_step_matches_a_numpy_rk4():
    p = ar.Params()
    model = ar.Model(p)
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, u = rng.uniform(-1, 1, 4), rng.uniform(-1, 1, 4)
        f3, t2, t7, dt = 52.0, 0.3, -0.4, 2e-3

        def deriv(x):
            qq, uu = x[:4], x[4:]
            return np.concatenate(
                [uu, np.linalg.solve(ref_mass_matrix(p, qq), ref_forcing(p, qq, uu, f3, t2, t7))]
            )

        x = np.concatenate([q, u])
        k1 = deriv(x)
        k2 = deriv(x + 0.5 * dt * k1)
        k3 = deriv(x + 0.5 * dt * k2)
        k4 = deriv(x + dt * k3)
        x1 = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q1, u1 = model.step(q, u, f3, t2, t7, dt)
        np.testing.assert_allclose(np.concatenate([q1, u1]), x1, rtol=TOL, atol=TOL)


def test_hover_inputs_are_an_equilibrium():
    model = ar.Model()
    for th in [0.0, 0.7, np.pi / 2, 2.5, -1.0]:
        f3, t2, t7 = model.hover_inputs(th)
        assert f3 == pytest.approx(5.35 * 9.81)
        assert t2 == t7
        acc = model.accelerations([1.0, 2.0, 0.0, th], [0, 0, 0, 0], f3, t2, t7)
        np.testing.assert_allclose(acc, 0.0, atol=1e-12)


@pytest.mark.parametrize("p", PARAMS)
def test_rotor_positions_match_eq11(p):
    for q, *_ in random_states():
        (xl, zl), (xr, zr) = ar.rotor_positions(q, p)
        (el, fl), (er, fr) = ref_rotors(p, q)
        assert (xl, zl, xr, zr) == pytest.approx((el, fl, er, fr), rel=TOL, abs=TOL)
        # The rotors are 2 d1 apart.
        assert np.hypot(xr - xl, zr - zl) == pytest.approx(2 * p.d1, rel=TOL)


def test_rotor_positions_default_params_and_end_effector():
    (xl, zl), (xr, zr) = ar.rotor_positions([1.0, 2.0, 0.0, 0.3])
    assert (xl, zl, xr, zr) == pytest.approx((0.59, 2.2, 1.41, 2.2), abs=1e-12)
    x, z = ar.end_effector([0.0, 0.0, 0.0, np.pi / 2])
    assert (x, z) == pytest.approx((0.0, -1.0), abs=1e-12)
    x, z = ar.end_effector((0.5, 1.0, 0.2, 0.1), ar.Params(l_b=2.0))
    assert (x, z) == pytest.approx((0.5 + 2 * np.cos(0.3), 1.0 - 2 * np.sin(0.3)), abs=1e-12)


def test_inputs_accept_sequences_and_arrays():
    model = ar.Model()
    q = [0.1, 0.2, 0.3, 0.4]
    expect = model.mass_matrix(q)
    for form in (tuple(q), np.array(q), np.array(q, dtype=np.float32), np.arange(4) * 0.1 + 0.1):
        np.testing.assert_allclose(model.mass_matrix(form), expect, atol=1e-7)
    # Integer arrays are converted.
    np.testing.assert_allclose(model.mass_matrix(np.array([0, 0, 1, 0])),
                               model.mass_matrix([0.0, 0.0, 1.0, 0.0]))


@pytest.mark.parametrize(
    "bad",
    [
        [0.0, 0.0, float("nan"), 0.0],
        [0.0, float("inf"), 0.0, 0.0],
        np.array([0.0, 0.0, 0.0, -np.inf]),
    ],
)
def test_non_finite_q_is_a_value_error(bad):
    model = ar.Model()
    with pytest.raises(ValueError, match=r"q\[\d\] must be a finite number"):
        model.mass_matrix(bad)
    with pytest.raises(ValueError, match="q"):
        ar.rotor_positions(bad)
    with pytest.raises(ValueError, match="q"):
        model.energy(bad, [0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"u\[\d\]"):
        model.forcing([0, 0, 0, 0], bad, 50, 0, 0)


@pytest.mark.parametrize("bad", [[1.0, 2.0, 3.0], [0.0] * 5, np.zeros((4, 1)), [[1, 2], [3, 4]], []])
def test_wrong_lengths_are_value_errors(bad):
    with pytest.raises(ValueError, match="q must"):
        ar.Model().mass_matrix(bad)


def test_other_invalid_numbers():
    model = ar.Model()
    z = [0.0, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="f3"):
        model.forcing(z, z, float("nan"), 0, 0)
    with pytest.raises(ValueError, match="t7"):
        model.accelerations(z, z, 50, 0, float("inf"))
    with pytest.raises(ValueError, match="dt"):
        model.step(z, z, 50, 0, 0, 0.0)
    with pytest.raises(ValueError, match="dt"):
        model.step(z, z, 50, 0, 0, float("nan"))
    with pytest.raises(ValueError, match="theta"):
        model.hover_inputs(float("nan"))
    with pytest.raises(TypeError):
        model.mass_matrix("abcd")
    with pytest.raises(TypeError):
        model.mass_matrix(None)


def test_wrap_angle():
    for a in np.linspace(-20, 20, 401):
        w = ar.wrap_angle(a)
        assert -np.pi < w <= np.pi
        assert np.isclose(np.cos(w), np.cos(a)) and np.isclose(np.sin(w), np.sin(a))
    assert ar.wrap_angle(np.pi) == pytest.approx(np.pi)
    assert ar.wrap_angle(-np.pi) == pytest.approx(np.pi)
    with pytest.raises(ValueError, match="a must be"):
        ar.wrap_angle(float("inf"))

"""Interface laws: homogeneous limits, the force-density integrals of Sec. 3.3, parity."""
import numpy as np
import pytest
from scipy.integrate import quad

from drillcosim.fmus.bitrock.laws import (bit_constants, homogeneous_law, layer_law, transition_law,
                               two_layer_law)
from drillcosim.fmus.bitrock.params import BitParams, RockLayer
from drillcosim.fmus.bitrock.profile import ParabolicProfile, UserProfile
from drillcosim.fmus.common.validation import ParameterError

BIT = BitParams()  # Table B.2 / 3.1: n = 6, zeta = 0.625, l_n = 1.2 mm, a = 10.8 cm, b = 22.2 cm
SOFT = RockLayer(epsilon=100e6, sigma=100e6, mu=0.5)  # Table 3.1
HARD = RockLayer(epsilon=200e6, sigma=200e6, mu=1.0)
C = bit_constants(BIT)
D = 2.0e-3  # m per revolution


def props(layer):
    return layer.epsilon, layer.sigma, layer.mu


def test_equal_layers_give_the_homogeneous_law_for_all_q():
    rng = np.random.default_rng(1)
    q, thz, thx = rng.uniform(0, 1, (3, 200))  # any fractions: equal layers must not care
    two = transition_law(D, q, thz, thx, C, props(HARD), props(HARD))
    one = homogeneous_law(D, *C, *props(HARD))
    for got, want in zip(two, one):
        # x (1 - t) + x t and (mu sigma)/sigma differ from x, mu by a few roundings
        np.testing.assert_allclose(got, want, rtol=1.6e-15)


@pytest.mark.parametrize("q, layer", [(0.0, SOFT), (1.0, HARD)], ids=["q=0 upper", "q=1 lower"])
def test_ends_of_the_transition_are_homogeneous(q, layer):
    two = transition_law(D, q, q, q, C, props(SOFT), props(HARD))
    one = homogeneous_law(D, *C, *props(layer))
    # beta = (mu sigma) / sigma: mu to two roundings
    np.testing.assert_allclose(two, one, rtol=4.5e-16)


def _density_integrals(q, profile, bit, upper, lower):
    """W_c, T_c, W_f, T_f from the force densities over the blade (3.8, 3.10, 3.16, 3.18)
    with the properties of the lower layer on r < q and of the upper one on r > q."""
    prop = lambda r, name: getattr(lower if r < q else upper, name)  # noqa: E731
    cos = lambda r: 1.0 / np.sqrt(1.0 + profile.df(r) ** 2)  # noqa: E731
    I = lambda g: quad(g, 0.0, 1.0, points=[q], epsabs=0, epsrel=1e-13)[0]  # noqa: E731
    l = bit.n * bit.l_n
    T_c = bit.a ** 2 * D * I(lambda r: prop(r, "epsilon") * r)
    W_c = bit.a * bit.zeta * D * I(lambda r: prop(r, "epsilon") * cos(r))
    W_f = bit.a * l * I(lambda r: prop(r, "sigma"))
    T_f = bit.a ** 2 * l * I(lambda r: prop(r, "mu") * prop(r, "sigma") * r / cos(r))
    return W_c, T_c, W_f, T_f


@pytest.mark.parametrize("profile", [ParabolicProfile(BIT.a_z),
                                     UserProfile(lambda r: BIT.a_z * r ** 1.5,
                                                 lambda r: 1.5 * BIT.a_z * np.sqrt(r))],
                         ids=["parabolic", "r^1.5"])
@pytest.mark.parametrize("q", [0.0, 0.13, 0.5, 0.87, 1.0])
def test_transition_law_equals_force_density_integrals(profile, q):
    bit = BitParams(b=BIT.a * profile.u_max)
    c = bit_constants(bit, profile)
    W_c, T_c, W_f_max, beta = transition_law(
        D, q, float(profile.theta_zeta_l(q)), float(profile.theta_xi_l(q)), c,
        props(SOFT), props(HARD))
    w_c, t_c, w_f, t_f = _density_integrals(q, profile, bit, SOFT, HARD)
    # quad at epsrel 1e-13 on two smooth pieces; quad_vec fractions at 1e-12
    for got, want in ((W_c, w_c), (T_c, t_c), (W_f_max, w_f), (beta, t_f / w_f)):
        assert got == pytest.approx(want, rel=1e-10)


def test_kernels_equal_python_twins():
    args_t = (D, 0.4, 0.55, 0.2, C, props(SOFT), props(HARD))
    assert transition_law(*args_t) == transition_law.py_func(*args_t)
    args_h = (D, *C, *props(SOFT))
    assert homogeneous_law(*args_h) == homogeneous_law.py_func(*args_h)
    d = np.linspace(-1e-3, 5e-3, 7)
    q = np.linspace(0, 1, 7)
    for got, want in zip(transition_law(d, q, q, q ** 2, C, props(SOFT), props(HARD)),
                         transition_law.py_func(d, q, q, q ** 2, C, props(SOFT), props(HARD))):
        np.testing.assert_array_equal(got, want)


def test_layer_law_with_parameter_objects():
    law = layer_law([1e-3, 2e-3], BIT, HARD)
    p = ParabolicProfile(BIT.a_z)
    np.testing.assert_allclose(law.W_c, BIT.a * BIT.zeta * p.theta_zeta * HARD.epsilon
                               * np.array([1e-3, 2e-3]), rtol=1e-15)
    np.testing.assert_allclose(law.T_c, 0.5 * BIT.a ** 2 * HARD.epsilon * np.array([1e-3, 2e-3]),
                               rtol=1e-15)
    np.testing.assert_allclose(law.W_f_max, BIT.n * HARD.sigma * BIT.a * BIT.l_n, rtol=1e-15)
    np.testing.assert_allclose(law.beta, 0.5 * HARD.mu * BIT.a * p.xi, rtol=1e-15)


def test_two_layer_law_api_ends_and_shape():
    d = np.full((3, 1), D)
    u = np.array([0.0, 1.0, BIT.a_z])
    law = two_layer_law(d, u, BIT, SOFT, HARD)
    assert law.W_c.shape == (3, 3)
    for got, want in zip(two_layer_law(D, BIT.a_z, BIT, SOFT, HARD), layer_law(D, BIT, HARD)):
        assert float(got) == pytest.approx(float(want), rel=1e-15)
    for got, want in zip(two_layer_law(D, 0.0, BIT, SOFT, HARD), layer_law(D, BIT, SOFT)):
        assert float(got) == pytest.approx(float(want), rel=1e-15)


def test_bad_input_is_named():
    with pytest.raises(ParameterError, match=r"u = 3.0 is outside the allowed range \[0, 2.05556\]"):
        two_layer_law(D, 3.0, BIT, SOFT, HARD)
    with pytest.raises(ParameterError, match=r"BitParams.l_n = -0.001 is outside"):
        layer_law(D, BitParams(l_n=-1e-3), SOFT)
    with pytest.raises(ParameterError, match=r"BitParams.a = 0.0 is outside the allowed range \(0, 0.5\] \(chosen: bits"):
        BitParams(a=0.0)
    with pytest.raises(ParameterError, match=r"does not match the profile"):
        bit_constants(BitParams(b=0.1), ParabolicProfile(BIT.a_z))

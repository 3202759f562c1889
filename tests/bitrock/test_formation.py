"""Layered formation: layer index and engagement (4.8), continuity, parity, bad input."""
import math

import numpy as np
import pytest

from drillcosim.fmus.bitrock.formation import Formation, formation_law, layer_state, locate
from drillcosim.fmus.bitrock.laws import bit_array, bit_constants, two_layer_law
from drillcosim.fmus.bitrock.params import BitParams, BitRockParams, RockLayer
from drillcosim.fmus.bitrock.profile import TAB_U, ParabolicProfile
from drillcosim.fmus.common.validation import ParameterError

BIT = BitParams()  # b = 0.222 m, a = 0.108 m
SOFT = RockLayer(epsilon=100e6, sigma=100e6, mu=0.5)
HARD = RockLayer(epsilon=200e6, sigma=200e6, mu=1.0)
H = 0.5
FORM = Formation.alternating(SOFT, HARD, H, 4, BIT.b)  # L = 0, 0.5, 1.0, 1.5, inf
ARR = FORM.arrays()
TABLE = ParabolicProfile(BIT.a_z).table()
C = bit_constants(BIT)
CB = bit_array(BIT)


def law_at(U_b, d=1e-3):
    return formation_law(U_b, d, ARR, CB, TABLE)


def test_interfaces_are_cumulative_thicknesses():
    np.testing.assert_array_equal(FORM.interfaces, [0.0, 0.5, 1.0, 1.5, math.inf])
    assert [x.epsilon for x in FORM.layers] == [100e6, 200e6, 100e6, 200e6]


@pytest.mark.parametrize("U_b, k, Z_b", [
    (-1.0, 1, BIT.b),          # above the top: layer 1 extends upward
    (0.1, 1, BIT.b),           # in layer 1: wholly in it
    (0.5, 2, 0.0),             # lowest point on interface L_1: starts entering layer 2
    (0.6, 2, 0.1),             # transition, Z_b = U_b - L_1
    (0.5 + BIT.b, 2, BIT.b),   # fully in layer 2
    (0.9, 2, BIT.b),
    (1.2, 3, 0.2),
    (7.0, 4, BIT.b),           # the last layer extends downward
])
def test_layer_index_and_engagement(U_b, k, Z_b):
    got_k, got_Z = locate(U_b, ARR, BIT.b)
    assert got_k == k
    assert got_Z == pytest.approx(Z_b, abs=1e-15)  # U_b - L_1 rounds at 1e-16 m


def test_upper_and_lower_layers_during_transition():
    s = FORM.state(0.6, BIT)
    assert (s.k_star, s.eps_u, s.eps_l, s.mu_u, s.mu_l) == (2, 100e6, 200e6, 0.5, 1.0)
    assert 0.0 < s.q < 1.0
    s = FORM.state(1.2, BIT)
    assert (s.k_star, s.eps_u, s.sigma_l) == (3, 200e6, 100e6)
    s = FORM.state(0.2, BIT)
    assert (s.k_star, s.q, s.eps_u, s.eps_l) == (1, 1.0, 100e6, 100e6)


@pytest.mark.parametrize("U_b", [0.5, 1.0, 1.5, 0.5 + BIT.b, 1.0 + BIT.b])
def test_law_is_continuous_across_interfaces(U_b):
    # at U_b = L_k the bit leaves "wholly in layer k" (q = 1 of the k-1|k transition) for
    # "q = 0 of the k|k+1 transition": the same law.  At L_k + b, q -> 1 continuously.
    before, after = law_at(U_b - 1e-12)[:4], law_at(U_b)[:4]
    # 1e-12 m of travel moves q by at most sqrt(1e-12 / a / a_z) = 2e-6 near the apex
    np.testing.assert_allclose(before, after, rtol=1e-5)


@pytest.mark.parametrize("q", [0.1, 0.3, 0.6, 0.9])
def test_formation_law_equals_two_layer_law(q):
    # U_b = L_1 + a f(q_i) at a table node: interpolation is exact there, up to the
    # rounding of (U_b - L_1)/a (~1e-15) against a cell width >= 1e-4 in u: the weight is
    # off by ~1e-11 of a cell across which the fractions change by ~5e-4
    i = round(q * (TABLE[TAB_U].size - 1))
    u = TABLE[TAB_U, i]
    got = law_at(H + BIT.a * u, 2e-3)
    want = two_layer_law(2e-3, u, BIT, SOFT, HARD)
    np.testing.assert_allclose(got[:4], [float(x) for x in want], rtol=1e-13)
    assert got[4] == 2


def test_kernels_equal_python_twins():
    for U_b in (-0.3, 0.2, 0.55, 0.7, 1.01, 3.0):
        assert locate(U_b, ARR, BIT.b) == locate.py_func(U_b, ARR, BIT.b)
        args = (U_b, ARR, BIT.b, BIT.a, TABLE)
        assert layer_state(*args) == layer_state.py_func(*args)
        args = (U_b, 1e-3, ARR, CB, TABLE)
        assert formation_law(*args) == formation_law.py_func(*args)


def test_flat_bit_switches_layers_at_once():
    bit = BitParams(b=0.0, profile="flat")
    form = Formation.alternating(SOFT, HARD, H, 3, 0.0)
    assert form.state(0.49, bit).eps_l == 100e6
    s = form.state(0.5, bit)
    assert (s.k_star, s.q, s.eps_l) == (2, 1.0, 200e6)


def test_from_params():
    p = BitRockParams(layers=(RockLayer(thickness=1.0), RockLayer()))
    assert Formation.from_params(p).interfaces.tolist() == [0.0, 1.0, math.inf]


def test_bad_input_is_named():
    with pytest.raises(ParameterError, match=r"Formation.layers\[1\].thickness = 0.1 m is thinner "
                                             r"than the bit height b = 0.222 m; allowed range \[0.222, inf\]"):
        Formation(layers=(SOFT, RockLayer(thickness=0.1)), b=0.222)
    with pytest.raises(ParameterError, match=r"RockLayer.thickness = 0.0 is outside the allowed range \(0, inf\]"):
        RockLayer(thickness=0.0)
    with pytest.raises(ParameterError, match=r"RockLayer.thickness = -1.0 is outside"):
        Formation.alternating(SOFT, HARD, -1.0, 3, 0.222)
    with pytest.raises(ParameterError, match=r"Formation.b = -0.1 is outside the allowed range \[0, inf\]"):
        Formation(b=-0.1)
    with pytest.raises(ParameterError, match=r"Formation.layers = \(\) is empty"):
        Formation(layers=())
    with pytest.raises(ParameterError, match=r"BitParams.b = 0.1 m differs from Formation.b"):
        FORM.state(0.3, BitParams(b=0.1))
    with pytest.raises(ParameterError, match=r"U_b = nan is outside"):
        FORM.state(math.nan, BIT)

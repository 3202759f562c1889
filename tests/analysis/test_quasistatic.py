"""Quasi-stationary E-S analysis (Sec. 3.4): friction lines, cutting point, efficiency."""
from dataclasses import replace

import numpy as np
import pytest

from drillcosim.fmus.bitrock.laws import two_layer_law
from drillcosim.fmus.bitrock.params import BitParams, RockLayer
from drillcosim.analysis.quasistatic import Transition
from drillcosim.fmus.common.validation import ParameterError

BIT = BitParams()  # Table B.2 + 3.1
SOFT = RockLayer(epsilon=100e6, sigma=100e6, mu=0.5)
HARD = RockLayer(epsilon=200e6, sigma=200e6, mu=1.0)
W_F_HARD = BIT.a * BIT.n * BIT.l_n * HARD.sigma  # 155.5 kN
U = np.linspace(0.0, BIT.a_z, 41)
W = np.array([170e3, 250e3, 400e3])[:, None]
PROFILES = ("parabolic", "linear")


def soft_to_hard(profile="parabolic", bit=BIT):
    return Transition(replace(bit, profile=profile), SOFT, HARD)


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("layer", [SOFT, HARD], ids=["soft", "hard"])
def test_homogeneous_friction_line(profile, layer):
    tr = Transition(replace(BIT, profile=profile), layer, layer)
    p = tr.profile
    for u in (0.0, 0.7, BIT.a_z):
        E_cp, S_cp = tr.cutting_point(u)
        assert float(E_cp) == pytest.approx(layer.epsilon, rel=1e-15)
        assert float(S_cp) == pytest.approx(BIT.zeta * p.theta_zeta * layer.epsilon, rel=1e-15)
        assert float(tr.mse(S_cp, u)) == pytest.approx(layer.epsilon, rel=1e-14)
        S1, S2 = 1.5 * S_cp, 4.0 * S_cp
        slope = (tr.mse(S2, u) - tr.mse(S1, u)) / (S2 - S1)
        # difference quotient of an affine function: relative round-off of E / (S2 - S1)
        assert float(slope) == pytest.approx(layer.mu * p.xi, rel=1e-13)


@pytest.mark.parametrize("profile", PROFILES)
def test_mse_equals_torque_of_the_laws(profile):
    # E of eq. (3.28) against 2 (T_c + beta W_f) / (a^2 d) from the interface laws, with
    # d from (3.25) and W_f = W - W_c (3.24) at its bound W_f_max (sliding contact)
    tr = soft_to_hard(profile)
    s = tr.state(W, U)
    law = two_layer_law(s.d, s.u, tr.bit, SOFT, HARD, tr.profile)
    np.testing.assert_allclose(law.W_c + law.W_f_max, s.W, rtol=1e-14)  # (3.24)
    E_law = 2.0 * (law.T_c + law.beta * law.W_f_max) / (BIT.a ** 2 * s.d)
    # (3.28) regroups the same terms: a few roundings apart
    np.testing.assert_allclose(s.E, E_law, rtol=4e-15)
    np.testing.assert_allclose(s.S, s.W / (BIT.a * s.d), rtol=1e-15)


@pytest.mark.parametrize("profile", PROFILES)
def test_efficiency_bounds_and_energy_above_cutting_point(profile):
    s = soft_to_hard(profile).state(W, U)
    assert np.all((s.eta > 0.0) & (s.eta <= 1.0))
    assert np.all(s.E >= s.E_cp)
    assert np.all(s.S >= s.S_cp)


@pytest.mark.parametrize("profile", PROFILES)
def test_sharp_bit_is_fully_efficient(profile):
    # 1 - eta = mu_l xi G_xi^f (S - S_cp) / E with S - S_cp = W_f / (a d) ~ l: slope 1
    l_n = np.array([1e-7, 1e-8, 1e-9, 1e-10])
    defect = [np.max(1.0 - soft_to_hard(profile, replace(BIT, l_n=x)).state(W, U).eta)
              for x in l_n]
    slope = np.polyfit(np.log(l_n), np.log(defect), 1)[0]
    assert slope == pytest.approx(1.0, abs=1e-3)  # O(l^2) terms bend it by ~1e-5 here
    assert defect[-1] < 1e-5
    sharp = soft_to_hard(profile, replace(BIT, l_n=0.0))
    np.testing.assert_allclose(sharp.state(W, U).eta, 1.0, rtol=1e-14)
    np.testing.assert_allclose(sharp.depth_of_cut(W, U), sharp.depth_of_cut_sharp(W, U),
                               rtol=1e-15)


@pytest.mark.parametrize("profile", PROFILES)
def test_soft_to_hard_efficiency_decreases_with_u(profile):
    eta = soft_to_hard(profile).efficiency(W, U)
    assert np.all(np.diff(eta, axis=1) < 0.0)
    assert np.all(np.diff(eta, axis=0) > 0.0)  # and increases with W (Fig. 3.12)


def test_parabolic_efficiency_drops_faster_at_small_u():
    # Fig. 3.13: for small u the parabola has more radius in the hard layer (q = sqrt(u/a_z)
    # against u/a_z), so its efficiency falls further from its soft-layer value
    u = U[(U > 0) & (U <= 0.5 * BIT.a_z)]
    drop = {p: (lambda e: e[:, :1] - e)(soft_to_hard(p).efficiency(W, np.r_[0.0, u]))[:, 1:]
            for p in PROFILES}
    assert np.all(drop["parabolic"] > drop["linear"])
    q_par, q_lin = soft_to_hard("parabolic").engagement(u)[0], soft_to_hard("linear").engagement(u)[0]
    assert np.all(q_par > q_lin)


def test_ratios_and_g_factors_at_the_ends():
    tr = soft_to_hard()
    assert tr.ratios() == (0.5, 0.5, 0.5)
    G_qc, G_xif, G_zetac = tr.g_factors(np.array([0.0, BIT.a_z]))
    np.testing.assert_allclose(G_qc, [0.5, 1.0], rtol=1e-15)     # g_eps, then 1
    np.testing.assert_allclose(G_xif, [0.5, 1.0], rtol=1e-15)    # g_mu, then 1
    np.testing.assert_allclose(G_zetac, [0.5, 1.0], rtol=1e-15)


def test_weight_below_wear_flat_force_is_rejected():
    tr = soft_to_hard()
    with pytest.raises(ParameterError, match=r"W = 150000.0 N is outside the allowed range "
                                             r"\(155520, inf\) N at u = 2.05556: .*wear-flat force"):
        tr.depth_of_cut(150e3, [0.0, BIT.a_z])
    with pytest.raises(ParameterError, match=r"W = 70000.0 N is outside the allowed range \(77760, inf\) N at u = 0"):
        tr.state(70e3, 0.0)
    assert float(tr.wear_flat_force(BIT.a_z)) == pytest.approx(W_F_HARD, rel=1e-15)


def test_engagement_outside_range_is_rejected():
    with pytest.raises(ParameterError, match=r"u = 2.1 is outside the allowed range \[0, 2.05556\]"):
        soft_to_hard().state(200e3, [0.0, 2.1])
    with pytest.raises(ParameterError, match=r"BitParams.zeta = 0.0 is outside"):
        soft_to_hard(bit=BitParams(zeta=0.0))

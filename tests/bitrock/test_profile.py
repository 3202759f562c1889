"""Bit profiles: closed forms against quadrature, inverses, tables, bad input (Sec. 3.2-3.3)."""
import numpy as np
import pytest

from drillcosim.fmus.bitrock.params import BitParams
from drillcosim.fmus.bitrock.profile import (FlatProfile, LinearProfile, ParabolicProfile, UserProfile,
                                  bisect_q_of_u, engaged_fractions, profile_for, quad_int_xi,
                                  quad_int_zeta)
from drillcosim.fmus.common.validation import ParameterError

A_Z = 0.222 / 0.108  # Table 3.1: b/a
Q = np.linspace(0.0, 1.0, 101)
# quad_vec runs at epsrel 1e-12 per segment; the cumulative sums add a few roundings
QUAD_RTOL = 1e-10


def user_parabola():
    return UserProfile(lambda r: A_Z * r ** 2, lambda r: 2.0 * A_Z * r, name="parabola")


@pytest.mark.parametrize("profile", [ParabolicProfile(A_Z), LinearProfile(A_Z),
                                     ParabolicProfile(0.2), LinearProfile(0.2)],
                         ids=["parabolic", "linear", "parabolic-ch4", "linear-ch4"])
def test_closed_forms_equal_quadrature(profile):
    np.testing.assert_allclose(profile.int_zeta(Q), quad_int_zeta(profile, Q), rtol=QUAD_RTOL)
    np.testing.assert_allclose(profile.int_xi(Q), quad_int_xi(profile, Q), rtol=QUAD_RTOL)
    assert profile.theta_zeta == pytest.approx(float(quad_int_zeta(profile, 1.0)), rel=QUAD_RTOL)
    assert profile.xi == pytest.approx(float(quad_int_xi(profile, 1.0)), rel=QUAD_RTOL)


def test_parabolic_closed_forms_of_parameters_md():
    p = ParabolicProfile(A_Z)
    assert p.theta_zeta == pytest.approx(np.arcsinh(2 * A_Z) / (2 * A_Z), rel=1e-15)
    assert p.xi == pytest.approx(((1 + 4 * A_Z ** 2) ** 1.5 - 1) / (6 * A_Z ** 2), rel=1e-14)


def test_small_a_z_tends_to_flat_bit():
    # xi = 1 + a_z^2 + O(a_z^4) and theta_zeta = 1 - 2 a_z^2 / 3 + O(a_z^4): no cancellation
    a_z = 1e-6
    p = ParabolicProfile(a_z)
    assert p.xi - 1.0 == pytest.approx(a_z ** 2, rel=1e-6)
    assert 1.0 - p.theta_zeta == pytest.approx(2 * a_z ** 2 / 3, rel=1e-4)


PROFILES = [ParabolicProfile(A_Z), LinearProfile(A_Z), FlatProfile(), user_parabola(),
            UserProfile.from_samples(np.linspace(0, 1, 21), A_Z * np.linspace(0, 1, 21) ** 3
                                     + 0.1 * np.linspace(0, 1, 21))]
IDS = ["parabolic", "linear", "flat", "user", "sampled"]


@pytest.mark.parametrize("profile", PROFILES, ids=IDS)
def test_upper_plus_lower_is_one(profile):
    np.testing.assert_allclose(profile.theta_zeta_u(Q) + profile.theta_zeta_l(Q), 1.0, rtol=1e-15)
    np.testing.assert_allclose(profile.theta_xi_u(Q) + profile.theta_xi_l(Q), 1.0, rtol=1e-15)
    assert profile.theta_zeta_l(1.0) == pytest.approx(1.0, rel=1e-15)
    assert profile.theta_xi_l(0.0) == 0.0


@pytest.mark.parametrize("profile", [p for p in PROFILES if p.name != "flat"],
                         ids=[i for i in IDS if i != "flat"])
def test_inverse_of_profile(profile):
    # q -> u = f(q) -> f^{-1}(u); bisection resolves q to 2^-60, closed forms to round-off
    np.testing.assert_allclose(profile.q_of_u(profile.f(Q)), Q, rtol=0, atol=1e-14)


def test_flat_bit_has_no_transition():
    p = FlatProfile()
    assert (p.theta_zeta, p.xi, p.u_max) == (1.0, 1.0, 0.0)
    assert p.q_of_u(0.0) == 1.0
    np.testing.assert_array_equal(p.theta_xi_l(Q), Q ** 2)


def test_user_parabola_equals_closed_form():
    closed, user = ParabolicProfile(A_Z), user_parabola()
    assert user.theta_zeta == pytest.approx(closed.theta_zeta, rel=QUAD_RTOL)
    assert user.xi == pytest.approx(closed.xi, rel=QUAD_RTOL)
    np.testing.assert_allclose(user.theta_zeta_l(Q), closed.theta_zeta_l(Q), rtol=QUAD_RTOL,
                               atol=1e-15)
    np.testing.assert_allclose(user.theta_xi_l(Q), closed.theta_xi_l(Q), rtol=QUAD_RTOL,
                               atol=1e-15)
    u = np.linspace(0.0, A_Z, 57)
    # bisection to 2^-60 against sqrt(u / a_z): the residual is round-off of f(mid)
    np.testing.assert_allclose(bisect_q_of_u(user, u), closed.q_of_u(u), rtol=0, atol=1e-14)


def test_samples_of_a_line_are_the_linear_profile():
    r = np.linspace(0.0, 1.0, 7)
    sampled, line = UserProfile.from_samples(r, A_Z * r), LinearProfile(A_Z)
    assert sampled.xi == pytest.approx(line.xi, rel=QUAD_RTOL)
    np.testing.assert_allclose(sampled.theta_zeta_l(Q), line.theta_zeta_l(Q), rtol=QUAD_RTOL,
                               atol=1e-15)


def test_sampled_parabola_converges_to_closed_form():
    # PCHIP through samples of a parabola: its slopes (harmonic-mean estimates) are
    # second-order accurate, so the integrals of f' converge at least at order 2 in h.
    closed = ParabolicProfile(A_Z)
    ns = np.array([11, 21, 41, 81])
    err = []
    for n in ns:
        r = np.linspace(0.0, 1.0, n)
        s = UserProfile.from_samples(r, A_Z * r ** 2)
        err.append(max(abs(s.xi - closed.xi), np.max(abs(s.theta_zeta_l(Q) - closed.theta_zeta_l(Q)))))
    slope = np.polyfit(np.log(1.0 / (ns - 1)), np.log(err), 1)[0]
    assert slope >= 2.0


def test_profile_for_bit_params():
    assert isinstance(profile_for(BitParams()), ParabolicProfile)
    assert profile_for(BitParams(profile="linear")).u_max == pytest.approx(A_Z, rel=1e-15)
    assert isinstance(profile_for(BitParams(b=0.0, profile="flat")), FlatProfile)


# --- tables for njit kernels -------------------------------------------------

def _table_errors(profile, n, u):
    t = profile.table(n)
    got = np.array([engaged_fractions(x, t) for x in u])
    q = profile.q_of_u(u)
    return (np.abs(got[:, 0] - q), np.abs(got[:, 1] - profile.theta_zeta_l(q)),
            np.abs(got[:, 2] - profile.theta_xi_l(q)))


def test_table_error_bound_at_the_apex():
    # First cell of a parabola: the chord of q = sqrt(u / a_z) on [0, a_z h^2] is off by
    # at most h/4 (at u = a_z h^2 / 4); q'' is smaller in all later cells.
    p, n = ParabolicProfile(A_Z), 257
    h = 1.0 / (n - 1)
    u = np.concatenate((A_Z * h ** 2 * np.linspace(0, 1, 101), np.linspace(0, A_Z, 2001)))
    eq, _, _ = _table_errors(p, n, u)
    assert eq.max() <= h / 4 + 1e-15
    assert eq[25] == pytest.approx(h / 4, rel=1e-12)  # the worst point, u = a_z h^2 / 4


@pytest.mark.parametrize("profile", [ParabolicProfile(A_Z), user_parabola()],
                         ids=["parabolic", "user"])
def test_table_interpolation_is_second_order_away_from_apex(profile):
    u = np.linspace(0.25 * A_Z, A_Z, 301) * (1 - 1e-3)
    ns = np.array([65, 129, 257, 513])
    err = [max(e.max() for e in _table_errors(profile, n, u)) for n in ns]
    slope = np.polyfit(np.log(1.0 / (ns - 1)), np.log(err), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.1)


def test_table_is_exact_at_nodes_and_ends():
    p = LinearProfile(A_Z)  # theta's linear/quadratic in q: nodes exact, ends clamp
    t = p.table(11)
    assert engaged_fractions(p.f(0.3), t) == pytest.approx((0.3, 0.3, 0.09), rel=1e-14)
    assert engaged_fractions(A_Z, t) == (1.0, 1.0, 1.0)
    assert engaged_fractions(0.0, t) == (0.0, 0.0, 0.0)
    assert engaged_fractions(0.0, FlatProfile().table(5)) == (1.0, 1.0, 1.0)


def test_engaged_fractions_parity_with_python():
    t = ParabolicProfile(A_Z).table()
    for u in np.linspace(-0.1, A_Z + 0.1, 37):
        assert engaged_fractions(u, t) == engaged_fractions.py_func(u, t)


# --- bad input ---------------------------------------------------------------

def test_non_monotone_profile_is_rejected():
    with pytest.raises(ParameterError, match=r"profile 'nose' is not increasing: f'\(r\) = "
                                             r"0.0 at r = 0.5;"):
        UserProfile(lambda r: r - r ** 2, lambda r: 1.0 - 2.0 * r, name="nose")
    with pytest.raises(ParameterError, match=r"profile 'dip' is not increasing: z = 0.1 at r = 0.5"):
        UserProfile.from_samples([0, 0.25, 0.5, 1.0], [0, 0.2, 0.1, 1.0], name="dip")


def test_profile_must_start_at_zero():
    with pytest.raises(ParameterError, match=r"f\(0\) = 0.1 must be 0"):
        UserProfile(lambda r: r + 0.1, lambda r: np.ones_like(r))


def test_u_outside_range_is_rejected():
    for p in (ParabolicProfile(A_Z), LinearProfile(A_Z), user_parabola()):
        with pytest.raises(ParameterError, match=r"u = 2.5 is outside the allowed range \[0, 2.05556\]"):
            p.q_of_u([0.0, 1.0, 2.5])
        with pytest.raises(ParameterError, match=r"u = -0.1 is outside"):
            p.q_of_u(-0.1)


def test_q_and_a_z_outside_range_are_rejected():
    with pytest.raises(ParameterError, match=r"q = 1.5 is outside the allowed range \[0, 1\]"):
        ParabolicProfile(A_Z).theta_zeta_l(1.5)
    with pytest.raises(ParameterError, match=r"ParabolicProfile.a_z = 0 is outside the allowed range \(0, inf\]"):
        ParabolicProfile(0)
    with pytest.raises(ParameterError, match=r"LinearProfile.a_z = -1.0 is outside"):
        LinearProfile(-1.0)

"""Steady state of Appendix C.1: closed forms, balances, and a fixed point of the BHA step."""
import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import quad

from drillcosim.fmus.bha_ast.stepper import BHAStepper
from drillcosim.fmus.common.validation import ParameterError
from drillcosim.presets import RPM, chapter5
from drillcosim.solvers.steady_state import steady_state

EPS = np.finfo(float).eps
GRID = [(H_0, rpm) for H_0 in (16.9e3, 56.6e3, 96.2e3) for rpm in (30.0, 120.0)]  # Sec. 5.4


def solve(model, **kw):
    s = chapter5(model, **kw)
    return s, steady_state(s.pipe, s.bha, s.bitrock, s.rig)


@pytest.mark.parametrize("model", ["BM", "AST"])
@pytest.mark.parametrize("H_0, rpm", GRID)
def test_closed_forms_and_balances(model, H_0, rpm):
    """C.3-C.12 written out here, with theta_zeta, xi by quadrature of (5.12), (5.10)."""
    s, ss = solve(model, H_0=H_0, rpm=rpm)
    bit, rock, bha, pipe = s.bitrock.bit, s.bitrock.layers[0], s.bha, s.pipe
    a_z = bit.b / bit.a
    theta_zeta = quad(lambda r: 1.0 / math.sqrt(1.0 + (2 * a_z * r) ** 2), 0.0, 1.0, epsrel=1e-14)[0]
    xi = quad(lambda r: 2.0 * r * math.sqrt(1.0 + (2 * a_z * r) ** 2), 0.0, 1.0, epsrel=1e-14)[0]
    Omega_0 = rpm * RPM
    W_g = (bha.M_a + bha.M_b) * bha.g
    W_f0 = bit.n * rock.sigma * bit.a * bit.l_n
    K_a = bit.a * bit.zeta * theta_zeta * rock.epsilon  # zeta* of (5.11a), not zeta of C.7
    V_0 = (W_g - H_0 - W_f0) / (2 * math.pi * K_a / Omega_0 + pipe.k_a * pipe.rho * pipe.A * pipe.L)
    rel = 1e-13  # quadrature (1e-14) against closed forms, and a few roundings
    assert ss.V_0 == pytest.approx(V_0, rel=rel) and ss.Omega_0 == Omega_0
    assert ss.d_n0 == pytest.approx(2 * math.pi * V_0 / (bit.n * Omega_0), rel=rel)  # C.5
    d = bit.n * ss.d_n0
    assert ss.W_c0 == pytest.approx(K_a * d, rel=rel)                                # 5.11a
    assert ss.T_c0 == pytest.approx(0.5 * bit.a ** 2 * rock.epsilon * d, rel=rel)    # 5.11b
    assert ss.W_f0 == pytest.approx(W_f0, rel=rel)
    assert ss.T_f0 == pytest.approx(0.5 * rock.mu * bit.a * xi * W_f0, rel=rel)       # 5.8b
    # interface force: the steady pipe (5.2b, 5.5a) and the BHA balance (5.18b / 5.22b)
    assert ss.W_L0 == pytest.approx(-H_0 - pipe.k_a * pipe.rho * pipe.A * V_0 * pipe.L, rel=rel)
    assert ss.W_L0 == pytest.approx(ss.W_b0 - W_g, rel=rel, abs=rel * W_g)
    assert ss.W_L0 < 0.0  # tension
    assert ss.T_L0 == pytest.approx(ss.T_b0 + (bha.D_phi_a + bha.D_phi_b) * Omega_0, rel=rel)
    assert ss.T_00 == pytest.approx(ss.T_L0 + pipe.k_t * pipe.rho * pipe.J * Omega_0 * pipe.L, rel=rel)
    if model == "AST":
        # C.8 (row 1 of 5.22b) and the constraint (5.24) at U_b = Phi_b = 0 (C.11)
        T_a = ss.T_L0 - bha.D_phi_a * Omega_0
        assert ss.W_L0 == pytest.approx(bha.K_b * ss.U_L0 - bha.M_a * bha.g - T_a / bha.alpha,
                                        rel=rel, abs=rel * W_g)
        assert ss.Phi_L0 * bha.alpha == pytest.approx(ss.U_L0, rel=4 * EPS)
    else:
        assert ss.U_L0 == ss.Phi_L0 == 0.0


@pytest.mark.parametrize("model", ["BM", "AST"])
@pytest.mark.parametrize("H_0, rpm", [(56.6e3, 60.0), (96.2e3, 30.0), (16.9e3, 120.0)])
def test_steady_state_is_a_fixed_point_of_the_bha_step(model, H_0, rpm):
    s, ss = solve(model, H_0=H_0, rpm=rpm)
    st = BHAStepper(s.bha, **ss.bha_state())
    n = 2000
    for _ in range(n):
        st.step(s.pipe.dt, ss.W_L0, ss.T_L0, ss.W_c0, ss.T_c0, ss.W_f0, ss.f_ratio)
        assert st.n_iter == 1  # warm start at the solution: the first sweep confirms it
    # The forces balance to round-off, so each step changes a velocity by a few ulps of
    # the terms it sums (u itself and dt x force / mass, the largest force terms being the
    # weight, W_f0 and for AST the spline's T_L0 / alpha); at worst that adds up linearly.
    dt, p = s.pipe.dt, s.bha
    F_big = p.M * p.g + ss.W_f0 + (ss.T_L0 / p.alpha if model == "AST" else 0.0)
    tol = 8 * n * EPS
    tol_V = tol * (ss.V_0 + dt * F_big / p.M_b)
    tol_Omega = tol * (ss.Omega_0 + dt * ss.T_L0 / p.I_b)
    for name, value, atol in (("V_b", ss.V_0, tol_V), ("V_L", ss.V_0, tol_V),
                              ("Omega_b", ss.Omega_0, tol_Omega), ("Omega_L", ss.Omega_0, tol_Omega)):
        assert abs(getattr(st, name) - value) <= atol, name
    assert st.W_f == ss.W_f0 and st.T_f == pytest.approx(ss.T_f0, rel=4 * EPS)
    # positions advance with the steady speeds; the AST spring keeps its compression U_L0
    assert st.U_b == pytest.approx(ss.V_0 * n * s.pipe.dt, rel=tol)
    assert st.U_L - st.U_b == pytest.approx(ss.U_L0, rel=0, abs=tol * max(st.U_L, 1.0))


@pytest.mark.parametrize("model", ["BM", "AST"])
def test_hook_load_lifting_the_bit_off_bottom_is_rejected(model):
    s = chapter5(model)
    W_g = s.bha.M * s.bha.g
    W_f0 = steady_state(s.pipe, s.bha, s.bitrock, s.rig).W_f0
    limit = W_g - W_f0
    for H_0 in (limit, 1.5 * limit):
        rig = dataclasses.replace(s.rig, H_0=H_0)
        with pytest.raises(ParameterError) as err:
            steady_state(s.pipe, s.bha, s.bitrock, rig)
        msg = str(err.value)
        assert f"RigInputs.H_0 = {H_0!r}" in msg and f"[0, {limit:g})" in msg and "V_0 <= 0" in msg
    just_below = dataclasses.replace(s.rig, H_0=limit * (1 - 1e-9))
    assert steady_state(s.pipe, s.bha, s.bitrock, just_below).V_0 > 0.0

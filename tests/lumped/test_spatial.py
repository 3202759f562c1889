"""Stabilizer friction on a disc (2.18-2.26) and the lumped BM / AST steps (2.3, 2.5)."""
import math

import numpy as np
import pytest

from drillcosim.fmus.bha_ast import kernels, spatial
from drillcosim.fmus.bha_ast.params import BHAParams
from drillcosim.fmus.drillpipe import lumped as pipe

RNG = np.random.default_rng(7)
EPS = np.finfo(float).eps


def angles(k=12):
    return np.linspace(0.0, 2.0 * math.pi, k, endpoint=False) + 0.1


@pytest.mark.parametrize("theta", angles())
def test_block_pushed_in_any_direction_sticks_iff_force_inside_disc(theta):
    """Block of mass m at rest on a plane, pushed by F: sticks iff |F| <= mu N, else it
    slips along F with acceleration (|F| - mu N)/m (one exact Moreau step, G = dt/m I)."""
    m, dt, muN = 3.0, 1e-2, 10.0
    e = np.array([math.cos(theta), math.sin(theta)])
    for F in (0.5 * muN, muN, 1.7 * muN):
        v = dt * F * e / m
        l0, l1, _ = spatial.disc_contact(v[0], v[1], dt / m, 0.0, dt / m, muN)
        v_end = v + dt / m * np.array([l0, l1])
        if F <= muN:
            np.testing.assert_allclose(v_end, 0.0, atol=10 * EPS * np.abs(v).max())
            np.testing.assert_allclose([l0, l1], -F * e, rtol=1e-14)
        else:
            # exact slip: acceleration (F - mu N)/m along e; relative error of round-off size
            np.testing.assert_allclose(v_end, dt * (F - muN) / m * e, rtol=1e-13, atol=1e-17)
            assert math.hypot(l0, l1) == pytest.approx(muN, rel=1e-15)


@pytest.mark.parametrize("theta", angles(7))
def test_sliding_block_decelerates_in_its_direction_and_stops(theta):
    """A block sliding at speed w0 in any direction decelerates at mu g along -w and stops
    at t = w0 / (mu g): the Moreau steps reproduce the exact speed at every step."""
    m, g, mu, dt, w0 = 2.0, 9.81, 0.4, 1e-3, 1.0
    e = np.array([math.cos(theta), math.sin(theta)])
    w = w0 * e
    for k in range(1, 400):
        l0, l1, _ = spatial.disc_contact(w[0], w[1], dt / m, 0.0, dt / m, mu * m * g)
        w = w + dt / m * np.array([l0, l1])
        exact = max(0.0, w0 - mu * g * k * dt)
        # 1e-12: round-off accumulated over a few hundred steps of size 1e-3
        np.testing.assert_allclose(w, exact * e, atol=1e-12)


def test_anisotropic_disc_solution_is_a_prox_fixed_point():
    """For any SPD G and v: lam = prox_C(lam - r gamma) for several r, with gamma = v + G lam
    (the definition 2.26), and the slip velocity points against lam."""
    for _ in range(200):
        A = RNG.normal(size=(2, 2))
        G = A @ A.T + 0.05 * np.eye(2)
        v = RNG.normal(size=2)
        rho = abs(RNG.normal())
        l0, l1, _ = spatial.disc_contact(v[0], v[1], G[0, 0], G[0, 1], G[1, 1], rho)
        lam = np.array([l0, l1])
        gam = v + G @ lam
        for r in (0.1, 1.0, 10.0):
            x = lam - r * gam
            p = np.array(spatial.prox_disc(x[0], x[1], rho))
            # 1e-11 of the scale of the data: round-off of the 2x2 solves and Newton steps
            np.testing.assert_allclose(p, lam, atol=1e-11 * (1 + np.abs(x).max()))
        if np.linalg.norm(lam) < rho * (1 - 1e-12):
            np.testing.assert_allclose(gam, 0.0, atol=1e-12 * (1 + np.abs(v).max()))
        else:
            assert gam @ lam <= 1e-12 * np.linalg.norm(gam) * rho


def _ast_matrices(p, dt, R):
    Minv = np.empty((3, 3))
    kernels.ast_inverse_mass(p.M_a, p.I_a, p.M_b, p.I_b, p.alpha, Minv)
    Wc, G = spatial.ast_matrices(Minv, R, p.alpha, dt)
    return Minv, Wc, G


def test_without_stabilizer_friction_the_steps_equal_the_chapter5_kernels():
    """Theta = 0 (rho = 0): bm_lumped_step / ast_lumped_step equal bm_step / ast_step with
    the same forces and the chapter-5 weights carried by the step (W_a = W_g = M g for BM,
    W_a = M_a g above the AST)."""
    p, dt, R = BHAParams(), 1e-3, 0.0829
    Minv2, Wc2, G2 = spatial.bm_matrices(p.M, p.I, R, dt)
    Minv3, Wc3, G3 = _ast_matrices(p, dt, R)
    for case in range(50):
        W_c, T_c = RNG.uniform(0, 8e4), RNG.uniform(0, 4e3)
        W_L, T_L = RNG.uniform(-1e5, 2e5), RNG.uniform(0, 1e4)
        W_f_max, f_ratio = 93e3, 0.05
        q0, u0 = RNG.normal(size=2), RNG.normal(size=2) * [0.01, 5]
        q, u, lam = q0.copy(), u0.copy(), np.zeros(2)
        kernels.bm_step(dt, p.M, p.I, p.D_phi, p.M * p.g, W_L, T_L, W_c, T_c, W_f_max, f_ratio,
                        p.prox_tol, 200, q, u, lam)
        q2, u2, lam2 = q0.copy(), u0.copy(), np.zeros(4)
        ok = spatial.bm_lumped_step(dt, Minv2, Wc2, G2, p.D_phi, p.M * p.g, W_L, T_L, W_c, T_c,
                                    W_f_max, f_ratio, 0.0, p.prox_tol, 200, 100, q2, u2, lam2,
                                    np.empty(2), np.empty(4))[1]
        assert ok
        # a few ulps: dt*(1/M)*lam against (dt/M)*lam
        np.testing.assert_allclose(u2, u, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(lam2[:2], lam, rtol=1e-12, atol=1e-9)
        q0, u0 = RNG.normal(size=3) * 0.01, RNG.normal(size=3) * [0.01, 0.01, 5]
        q, u, lam = q0.copy(), u0.copy(), np.zeros(2)
        ok1 = kernels.ast_step(dt, Minv3, p.alpha, p.K_b, p.D_b, p.D_phi_a, p.D_phi_b,
                               p.M_a * p.g, 4e4, W_L, T_L, W_c, T_c, W_f_max, f_ratio,
                               p.prox_tol, 200, q, u, lam)[1]
        q3, u3, lam3 = q0.copy(), u0.copy(), np.zeros(6)
        ok2 = spatial.ast_lumped_step(dt, Minv3, Wc3, G3, p.alpha, p.K_b, p.D_b, p.D_phi_a,
                                      p.D_phi_b, p.M_a * p.g, 4e4, W_L, T_L, W_c, T_c, W_f_max,
                                      f_ratio, 0.0, 0.0, p.prox_tol, 200, 100, q3, u3, lam3,
                                      np.empty(3), np.empty(6))[1]
        assert ok1 == ok2
        if ok1:
            # the JOR iterates stop within tol = 1e-12 of their sets: same fixed point
            np.testing.assert_allclose(u3, u, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(q3, q, rtol=1e-12, atol=1e-15)


def test_contact_directions_match_the_spline_kinematics():
    """The stabilizer above the AST slides with [V, R Omega], Omega = Omega_b + (V - V_b)/alpha (2.24)."""
    alpha, R = 0.064, 0.0829
    Wc = np.empty((3, 6))
    spatial.ast_contact_directions(R, alpha, Wc)
    u = RNG.normal(size=3)
    gam = Wc.T @ u
    assert gam[2] == u[0]
    assert gam[3] == pytest.approx(R * kernels.ast_omega_L(alpha, *u), rel=1e-14)
    np.testing.assert_array_equal(gam[[0, 1, 4]], [u[1], u[2], u[1]])
    assert gam[5] == pytest.approx(R * u[2], rel=1e-15)


def test_lumped_pipe_twist_step_is_exact_for_held_speeds():
    theta, t, Phi_L = 0.3, 0.0, -0.3
    for _ in range(100):
        dt, Om0, OmL = RNG.uniform(1e-4, 1e-2), 8.0, RNG.uniform(0, 16)
        theta = pipe.lumped_pipe_twist_step(dt, theta, Om0, OmL)
        t += dt
        Phi_L += dt * OmL
        assert theta == pytest.approx(Om0 * t - Phi_L, abs=1e-12)
    W_L, T_L = pipe.lumped_pipe_forces(831.87, 1035.0, 6e5, 4e5, theta, 4e-3)
    assert (W_L, T_L) == (6e5 - 4e5 - 1035.0 * 4e-3, 831.87 * theta)
    assert pipe.lumped_pipe_surface(T_L, 4e-3) == (T_L, 4e-3)


def test_kernel_parity_with_py_func():
    p, dt, R = BHAParams(), 1e-3, 0.0829
    Minv3, Wc3, G3 = _ast_matrices(p, dt, R)
    for _ in range(20):
        A = RNG.normal(size=(2, 2))
        G = A @ A.T + 0.1 * np.eye(2)
        args = (*RNG.normal(size=2), G[0, 0], G[0, 1], G[1, 1], abs(RNG.normal()))
        assert spatial.disc_contact(*args) == spatial.disc_contact.py_func(*args)
        assert spatial.prox_disc(*args[:2], args[-1]) == spatial.prox_disc.py_func(*args[:2], args[-1])
        args = (6e5 - 4e5, *RNG.normal(size=2))
        assert pipe.lumped_pipe_forces(831.0, 1035.0, 6e5, 4e5, 0.3, 1e-3) == \
            pipe.lumped_pipe_forces.py_func(831.0, 1035.0, 6e5, 4e5, 0.3, 1e-3)
        q0, u0 = RNG.normal(size=3) * 0.01, RNG.normal(size=3) * [0.01, 0.01, 5]
        outs = []
        for f in (spatial.ast_lumped_step, spatial.ast_lumped_step.py_func):
            q, u, lam = q0.copy(), u0.copy(), np.zeros(6)
            r = f(dt, Minv3, Wc3, G3, p.alpha, p.K_b, p.D_b, p.D_phi_a, p.D_phi_b, 0.0, 4e4, 1e5,
                  5e3, 5e4, 2e3, 93e3, 0.05, 3e4, 2e4, p.prox_tol, 200, 1000, q, u, lam,
                  np.empty(3), np.empty(6))
            outs.append((r, q, u, lam))
        assert outs[0][0] == outs[1][0]
        for a, b in zip(outs[0][1:], outs[1][1:]):
            # fused multiply-add in compiled code: agreement to a few ulps
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    Gn, Gp = np.empty((6, 6)), np.empty((6, 6))
    spatial.delassus(dt, Minv3, Wc3, Gn)
    spatial.delassus.py_func(dt, Minv3, Wc3, Gp)
    np.testing.assert_allclose(Gn, Gp, rtol=1e-14)
    np.testing.assert_allclose(Gn, dt * Wc3.T @ Minv3 @ Wc3, rtol=1e-12, atol=1e-20)

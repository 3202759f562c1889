"""Energy balance of the coupled chapter-5 system (pipe + BHA + bit-rock contact).

Over a run, the work of the rig (hook-load and top drive at x = 0) and of gravity on the
BHA equals the dissipation (pipe damping k_a, k_t; BHA dampers; wear-flat friction; the
cutting work that goes into the rock) plus the change of stored energy (pipe strain and
kinetic energy, BHA kinetic and AST spring energy).  The schemes are first order, so the
balance residual of a run is O(dt): it must be small against the energy throughput and
halve when dt halves.  The components' own steppers are stepped in the order of the
monolithic loop (pipe -> bit-rock -> BHA).
"""
import dataclasses as dc

import pytest

from drillcosim.solvers.chapter5 import initial_model
from drillcosim.presets import chapter5


def balance_residual(model: str, dt: float, t_end: float = 3.0) -> tuple[float, float]:
    s = chapter5(model=model)
    s = dc.replace(s, pipe=dc.replace(s.pipe, dt=dt))
    s = dc.replace(s, bitrock=dc.replace(s.bitrock, n_theta=int(round(1e-3 / dt * 166))))
    m = initial_model(s, dV_b=2e-3)     # a transient with stick and slip
    pipe, br, bha, bp = m.pipe, m.bitrock, m.bha, m.system.bha
    W_g_b = (bp.M_b if bha.ast else bp.M) * bp.g    # weight acting on the bit coordinate
    W_g_L = bp.M_a * bp.g if bha.ast else 0.0        # ... and on the upper section (AST)
    H_0, Om_0 = s.rig.H_0, s.rig.Omega_0

    def stored():
        return pipe.stored_energy() + bha.kinetic_energy() + bha.spring_energy()

    def gravity_potential():
        return -W_g_b * bha.U_b - W_g_L * (bha.U_L if bha.ast else 0.0)

    def sources():
        """Rig power at x = 0 minus all dissipation [W], at the current level."""
        cut = br.W_c * bha.V_b + br.T_c * bha.Omega_b
        return (pipe.power_top() - pipe.dissipation() - bha.dissipated_power() - cut)

    E0 = stored() + gravity_potential()
    work, throughput = 0.0, 0.0
    p_prev = sources()
    for _ in range(round(t_end / dt)):
        pipe.step(bha.V_L, bha.Omega_L, H_0, Om_0)
        br.step(dt, bha.V_b, bha.Omega_b, bha.U_b)
        bha.step(dt, pipe.W_L, pipe.T_L, br.W_c, br.T_c, br.W_f_max, br.f_ratio)
        p_now = sources()
        work += 0.5 * dt * (p_prev + p_now)
        throughput += 0.5 * dt * (abs(p_prev) + abs(p_now))
        p_prev = p_now
    residual = stored() + gravity_potential() - E0 - work
    return residual, throughput


@pytest.mark.parametrize("model", ["BM", "AST"])
def test_energy_balance_is_first_order_in_dt(model):
    r1, thr = balance_residual(model, 1e-3)
    r2, _ = balance_residual(model, 5e-4)
    # small against the energy that flows through the system (first order at dt = 1 ms:
    # measured 1.9e-3 (BM) and 2.4e-3 (AST) of the throughput; bound 5e-3) ...
    assert abs(r1) < 5e-3 * thr, (r1, thr)
    # ... and a discretization error: halving dt roughly halves it (first order; the band
    # allows for the non-smooth stick-slip events that the two runs resolve differently)
    assert 1.4 < abs(r1 / r2) < 3.0, (r1, r2)

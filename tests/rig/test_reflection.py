"""Torsional waves at the top drive, in the coupled DrillPipe + TopDrive co-simulation: the
reflection coefficient of each controller against the analytic one of its impedance.

A harmonic bottom speed Omega_L = Omega_ss + a sin(w t) (a source FMU; the pipe's bottom
velocity inputs are held otherwise, no BHA) sends torsional waves up the pipe.  At the top
the invariants of (5.27), alpha = Omega_0 + T_0 / Z (downgoing) and beta = Omega_0 - T_0 / Z
(arriving), are fitted at w over whole periods once the switch-on transient has decayed;
the measured coefficient is that of the velocity wave, r = alpha / beta (the torque wave's is
-r).  Analytic: r = (Z - Z_td) / (Z + Z_td) with Z_td(w) = kp + ki / (i w) + i w J_td
(Z-Torque: divided by 1 + C (1 - F) / Z, drillcosim.fmus.rig.tuning.impedance).
"""
import math

import numpy as np
import pytest

from drillcosim.cosim.master import simulate
from drillcosim.cosim.system import parse_system
from drillcosim.fmus.rig.params import TopDriveParams
from drillcosim.fmus.rig.tuning import impedance, reflection

OMEGA_SS, T0_SS = 2.0 * math.pi, 5e3
H = 1e-3                    # macro step = the pipe's and the top drive's dt
T_END, T_FIT = 40.0, 15.0   # s; the fit uses the whole periods of the last T_FIT seconds
AMPLITUDE = 0.2             # rad/s at the bottom
FREQUENCIES = (2.0, TopDriveParams().omega_s, 6.0, 14.0)


def measured_reflection(fmu_dir, controller, w):
    params = TopDriveParams(controller=controller)
    data = {
        "stop_time": T_END, "macro_step": H, "order": ["source", "topdrive", "pipe"],
        "outputs": ["pipe.T_0", "topdrive.Omega_0"],
        "connections": [["source.y", "pipe.Omega_L"], ["pipe.T_0", "topdrive.T_0"],
                        ["topdrive.Omega_0", "pipe.Omega_0"]],
        "components": {
            "source": {"fmu": str(fmu_dir / "HarmonicSource.fmu"),
                       "parameters": {"offset": OMEGA_SS, "amplitude": AMPLITUDE, "omega": w,
                                      "t_ramp": 5.0}},
            "topdrive": {"fmu": str(fmu_dir / "TopDrive.fmu"),
                         "parameters": {"controller": controller, "Omega_init": OMEGA_SS,
                                        "T0_init": T0_SS, "Omega_set": OMEGA_SS}},
            "pipe": {"fmu": str(fmu_dir / "DrillPipe.fmu"),
                     "parameters": {"Omega_ss": OMEGA_SS, "T0_ss": T0_SS, "V_L": 0.0,
                                    "H_0": 0.0}},
        },
    }
    run = simulate(parse_system(data))
    assert run.ok, run.message
    t = run.time
    n_periods = math.floor(T_FIT * w / (2.0 * math.pi))
    fit = t >= t[-1] - n_periods * 2.0 * math.pi / w - 0.5 * H
    T_0, Om = run.values["pipe.T_0"][fit], run.values["topdrive.Omega_0"][fit]
    basis = np.column_stack([np.exp(1j * w * t[fit]), np.exp(-1j * w * t[fit]),
                             np.ones(fit.sum())])
    amp = lambda x: np.linalg.lstsq(basis, x.astype(complex), rcond=None)[0][0]
    Z = params.Z
    return amp(Om + T_0 / Z) / amp(Om - T_0 / Z), params


@pytest.fixture(scope="module")
def coefficients(rig_fmus):
    return {(c, w): measured_reflection(rig_fmus, c, w)
            for c in ("stiff", "softtorque", "ztorque") for w in FREQUENCIES}


def discretization_bound(w, kp, ki, J, Z, tau_f):
    """First-order bound of |r - exact| from the discrete loop.  The top drive sees T_0 one
    macro step late: Z_td times exp(i w H), |dZ_td| <= w H |Z_td|.  Backward Euler on the
    rotor (i w J) and on the integral (ki / (i w)) and the explicit torque filter F each
    change their term by at most w H / 2 relative; with Z_td = N / D, N = C + i w J,
    D = 1 + C (1 - F) / Z (D = 1 without Z-Torque), C = kp + ki / (i w), each term's
    change enters through its partial derivative.  Then |dr| <= 2 Z |dZ_td| / |Z + Z_td|^2.
    (The terms are weighed by their own size, not by |Z_td|: at SoftTorque's omega_s the
    reactances w J_td and ki / w cancel, each far larger than Z_td = Z.)"""
    s = 1j * w
    C, b = kp + ki / s, s * J
    hp = 0.0 if math.isinf(tau_f) else s * tau_f / (1.0 + s * tau_f)
    N, D = C + b, 1.0 + C * hp / Z
    Z_td = N / D
    terms = [(1.0 / D - N * hp / (Z * D * D), ki / s), (1.0 / D, b), (-N * C / (Z * D * D), hp)]
    dZ = w * H * abs(Z_td) + 0.5 * w * H * sum(abs(d) * abs(x) for d, x in terms)
    return 2.0 * Z * dZ / abs(Z + Z_td) ** 2


TRANSIENT = 0.02
"""Chosen: what is left of the switch-on transient in the fit; the pipe's damping
k_t = 0.5 1/s decays it as exp(-k_t t / 2), below 2 % of the drive from t = 25 s on."""


@pytest.mark.parametrize("controller", ["stiff", "softtorque", "ztorque"])
def test_the_reflection_at_the_top_is_the_controllers_impedance(coefficients, controller):
    for w in FREQUENCIES:
        r, p = coefficients[(controller, w)]
        kp, ki = p.gains()
        tau_f = p.tau_f if controller == "ztorque" else math.inf
        exact = reflection(impedance(w, kp, ki, p.J_td, p.Z, tau_f), p.Z)
        bound = discretization_bound(w, kp, ki, p.J_td, p.Z, tau_f) + TRANSIENT
        assert abs(r - exact) <= bound, (controller, w, r, exact, bound)


def test_each_controller_reflects_as_designed(coefficients):
    """Stiff: nearly full reflection at every frequency (|r| >= 49/51 analytically, minus the
    tolerance above); Z-Torque: absorbing in its band 1 / tau_f << w << kp / J_td (w = 2 and
    omega_s here; analytic 0.05 and 0.10, plus the tolerance); SoftTorque: least reflection
    at omega_s, its tuning frequency (analytic 0)."""
    p = {c: TopDriveParams(controller=c) for c in ("stiff", "softtorque", "ztorque")}

    def tol(c, w):
        kp, ki = p[c].gains()
        tau_f = p[c].tau_f if c == "ztorque" else math.inf
        return discretization_bound(w, kp, ki, p[c].J_td, p[c].Z, tau_f) + TRANSIENT

    omega_s = p["softtorque"].omega_s
    for w in FREQUENCIES:
        assert abs(coefficients[("stiff", w)][0]) >= 49.0 / 51.0 - tol("stiff", w)
    for w in (2.0, omega_s):
        assert abs(coefficients[("ztorque", w)][0]) <= 0.1 + tol("ztorque", w)
    soft = {w: abs(coefficients[("softtorque", w)][0]) for w in FREQUENCIES}
    assert min(soft, key=soft.get) == omega_s
    assert soft[omega_s] <= tol("softtorque", omega_s)

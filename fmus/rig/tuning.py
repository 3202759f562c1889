"""Tuning rules of the top-drive speed controllers: the gains each rule derives and the
frequency of the first torsional stick-slip mode they are tuned to.

Impedances are in N m s/rad.  The top drive's impedance seen by a torsional wave at the
surface is Z_td(w) = kp + ki / (i w) + i w J_td (the PI controller in parallel with the
rotor inertia); a velocity wave arriving from below is reflected with the coefficient
r = (Z - Z_td) / (Z + Z_td), Z = J G / c_t the pipe's characteristic impedance.
"""
from __future__ import annotations

import math

STIFF_FACTOR = 50.0
"""Chosen: the stiff (conventional) controller's kp = STIFF_FACTOR Z.  Since Re Z_td = kp,
|r| >= (kp - Z) / (kp + Z) = 49/51 = 0.96 at every frequency: nearly a velocity source, the
fully reflecting top of the thesis's prescribed-speed model (5.5b)."""


def first_mode_frequency(L: float, c_t: float, I_pipe: float, J_bha: float) -> float:
    """Angular frequency [rad/s] of the first torsional mode of a pipe of length L, wave
    speed c_t and inertia I_pipe = rho J L, fixed at the top, with the BHA inertia J_bha at
    the bottom: the first root beta in (0, pi/2) of beta tan(beta) = I_pipe / J_bha,
    omega_s = beta c_t / L.

    Boundary conditions: the stick-slip that SoftTorque is tuned against grows on a rig with
    a stiff speed controller, whose top is a node of the angular velocity (fixed), and the
    bit end carries the BHA as a lumped inertia (the BHA of chapter 5 is short and stiff next
    to the pipe); Kyllingstad and Nessjoen (SPE/IADC 119660, 2009) tune to the lowest natural
    frequency of this string.  Limits: J_bha -> 0 gives the quarter wave beta = pi / 2;
    J_bha >> I_pipe gives beta = sqrt(I_pipe / J_bha), omega_s = sqrt(G J / (L J_bha)), the
    pipe as a massless spring on the BHA.  beta tan(beta) increases on (0, pi/2), so
    bisection finds the root to round-off.
    """
    ratio = I_pipe / J_bha
    lo, hi = 0.0, 0.5 * math.pi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid * math.tan(mid) < ratio:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 4.0 * math.ulp(hi):
            break
    return 0.5 * (lo + hi) * c_t / L


def stiff_gains(Z: float, J_td: float) -> tuple[float, float]:
    """(kp, ki) of the stiff speed controller: kp = STIFF_FACTOR Z and ki = kp^2 / (4 J_td),
    the critically damped speed loop J s^2 + kp s + ki of the rotor on a constant load
    (chosen: no overshoot of a set-point step)."""
    kp = STIFF_FACTOR * Z
    return kp, kp * kp / (4.0 * J_td)


def softtorque_gains(Z: float, J_td: float, omega_s: float) -> tuple[float, float]:
    """(kp, ki) of SoftTorque (Kyllingstad and Nessjoen, "A New Stick-Slip Prevention
    System", SPE/IADC 119660, 2009): kp = Z and ki = omega_s^2 J_td, so that at w = omega_s
    the integral's and the inertia's reactances cancel (ki / omega_s = omega_s J_td) and
    Z_td(omega_s) = Z: the stick-slip mode's waves are absorbed at the top."""
    return Z, omega_s * omega_s * J_td


def impedance(w, kp: float, ki: float, J_td: float, Z: float = math.nan,
              tau_f: float = math.inf):
    """Top-drive impedance Z_td(w) = -T_0 / Omega_0 for small harmonic perturbations at
    angular frequency w (complex, numpy arrays allowed), set-point held.

    PI controller C = kp + ki / (i w) on the rotor J_td: T_0 = -(C + i w J_td) Omega_0.  With
    Z-Torque (finite tau_f) the commanded speed is lowered by (T_0 - Tf) / Z with the
    torque filter F = 1 / (1 + i w tau_f): Z_td = (C + i w J_td) / (1 + C (1 - F) / Z),
    which tends to Z where C >> Z and w tau_f >> 1 (Dwars, "Recent Advances in Soft Torque
    Rotary Systems", SPE/IADC 173037, 2015: the top behaves as the pipe's impedance)."""
    s = 1j * w
    C = kp + ki / s
    if math.isinf(tau_f):
        return C + s * J_td
    high_pass = s * tau_f / (1.0 + s * tau_f)
    return (C + s * J_td) / (1.0 + C * high_pass / Z)


def reflection(Z_td, Z: float):
    """Reflection coefficient of a torsional velocity wave at the top, r = (Z - Z_td) /
    (Z + Z_td): the downgoing invariant alpha_t(0) = Omega + T / Z over the arriving
    beta_t(0) = Omega - T / Z (5.27).  The torque wave's coefficient is -r."""
    return (Z - Z_td) / (Z + Z_td)

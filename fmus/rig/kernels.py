"""Rig kernels: the top drive's speed controller and the auto-driller, stepped with their
inputs held over a macro step.

Top drive (the discrete equations are fixed so that every implementation agrees to
round-off; this operation order is part of them).  State s = (W, I, Tf): rotor speed,
controller integral, filtered surface torque.  Per internal step of length dt:

    Wc = Omega_set                      (stiff, softtorque)
    Wc = Omega_set - (T_0 - Tf) / Z     (ztorque)
    den = J_td + dt kp + dt^2 ki
    W'  = (J_td W + dt (kp Wc + ki I + dt ki Wc - T_0)) / den
    I'  = I + dt (Wc - W')
    Tm  = kp (Wc - W') + ki I'

the backward-Euler step of J_td dW/dt = Tm - T_0, Tm = kp (Wc - W) + ki I, dI/dt = Wc - W.
If |Tm| > T_max: Tm = copysign(T_max, Tm), W' = W + dt (Tm - T_0) / J_td and I' = I
(clamping anti-windup), the step is saturated.  Z-Torque's filter then steps explicitly,
Tf' = Tf + (dt / tau_f) (T_0 - Tf) (dt <= tau_f).
"""
from __future__ import annotations

import math

from numba import njit

# indices of the top drive's constant array
TD_J, TD_KP, TD_KI, TD_TMAX, TD_Z, TD_TAU, TD_ZTORQUE = range(7)
# indices of the drawworks' constant array
DW_ROP, DW_W, DW_KP, DW_KI, DW_HMIN, DW_HMAX, DW_HINIT = range(7)


@njit(cache=True)
def topdrive_steps(m, dt, s, u, c, y):
    """m internal steps of length dt (module doc) with u = (T_0, Omega_set) held.

    s = (W, I, Tf) in place; c the constants (TD_* indices; c[TD_ZTORQUE] = 1.0 selects
    Z-Torque); y = (Omega_0, T_m, saturated) written after the last step, saturated = 1.0 if
    any step saturated."""
    T_0, W_set = u[0], u[1]
    J, kp, ki, T_max = c[TD_J], c[TD_KP], c[TD_KI], c[TD_TMAX]
    Z, tau_f, ztorque = c[TD_Z], c[TD_TAU], c[TD_ZTORQUE] == 1.0
    W, I, Tf = s[0], s[1], s[2]
    Tm = y[1]
    saturated = 0.0
    for _ in range(m):
        Wc = W_set - (T_0 - Tf) / Z if ztorque else W_set
        den = J + dt * kp + dt * dt * ki
        W_new = (J * W + dt * (kp * Wc + ki * I + dt * ki * Wc - T_0)) / den
        I_new = I + dt * (Wc - W_new)
        Tm = kp * (Wc - W_new) + ki * I_new
        if abs(Tm) > T_max:
            Tm = math.copysign(T_max, Tm)
            W_new = W + dt * (Tm - T_0) / J
            I_new = I
            saturated = 1.0
        if ztorque:
            Tf = Tf + (dt / tau_f) * (T_0 - Tf)
        W, I = W_new, I_new
    s[0], s[1], s[2] = W, I, Tf
    y[0], y[1], y[2] = W, Tm, saturated


@njit(cache=True)
def drawworks_steps(m, dt, s, u, c, y):
    """m internal steps of length dt of the auto-driller with u = (V_0, W_set, V_set) held.

    "wob" (c[DW_ROP] = 0): H_0 = W_string - W_set, the static balance of the weight on bit
    (Appendix C.1 at V_0 = 0).  "rop": e = V_set - V_0, I' = I + dt e and H_0 = H_init -
    kp e - ki I' (a string too slow gets a lower hook-load, more weight on the bit).  Either
    is clamped to [H_min, H_max]; a clamped rop step keeps I (anti-windup).  s = (I,) in
    place; y = (H_0, saturated) after the last step, saturated = 1.0 if any step clamped."""
    V_0, W_set, V_set = u[0], u[1], u[2]
    H_min, H_max = c[DW_HMIN], c[DW_HMAX]
    rop = c[DW_ROP] == 1.0
    I = s[0]
    H = y[0]
    saturated = 0.0
    for _ in range(m):
        if rop:
            e = V_set - V_0
            I_new = I + dt * e
            H = c[DW_HINIT] - c[DW_KP] * e - c[DW_KI] * I_new
        else:
            I_new = I
            H = c[DW_W] - W_set
        if H < H_min or H > H_max:
            H = min(max(H, H_min), H_max)
            I_new = I
            saturated = 1.0
        I = I_new
    s[0] = I
    y[0], y[1] = H, saturated

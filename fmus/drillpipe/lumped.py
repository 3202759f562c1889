"""Lumped drill pipe of chapters 2 and 4: a torsional spring C_p to the top drive, the
hook-load and the submerged weight on the lumped mass, axial damping D (eqs. 2.3, 2.5, 4.28).

The pipe's mass and inertia are lumped into the BHA above the AST (presets), so the pipe
itself is massless: it passes the same signals as the distributed pipe, computed from the
interface state.  Its only state is the twist theta = Phi_0 - Phi_L between the top drive
(angle Phi_0, speed Omega_0) and the interface (Phi_L, Omega_L).

Signals (SI, downward and clockwise positive): inputs V_L, Omega_L (interface velocities),
H_0 (hook-load), Omega_0 (top-drive speed); outputs W_L, T_L (on the BHA), T_0 (surface
torque) and V_0 (hook speed).

Time stepping (Moreau's midpoint rule, Algorithm B.1).  The BHA step over [t, t + h] needs
W_L, T_L at the midpoint t + h/2 with the velocities at t (B.36-B.37).  The pipe keeps the
twist at the previous step's midpoint; a step with the interface speed Omega_L(t) (the
BHA's end velocity of the previous step) carries it to this step's midpoint over
:func:`midpoint_interval` (the previous midpoint to t at the previous end velocity, t to
the new midpoint at the same velocity, as q^E = q^M + u^E h/2 and q^M = q^B + u^B h/2
do): theta^M = Omega_0 t^M - Phi_L^M exactly for Omega_0 held.  The monolithic solver
(:mod:`drillcosim.solvers.lumped`) and the pipe FMU both step the twist this way.
"""
from __future__ import annotations

from numba import njit


@njit(cache=True)
def lumped_pipe_forces(C_p, D, W_s, H_0, theta, V_L):
    """Force and torque on the lumped mass, eqs. (2.3) / (4.28)-(4.29) / (2.5) row 1.

    W_L = W_s - H_0 - D V_L (submerged weight carried by the lumped mass, hook-load,
    axial viscous friction) and T_L = C_p theta, theta = Omega_0 t - Phi_L the twist.
    Returns (W_L, T_L).
    """
    return W_s - H_0 - D * V_L, C_p * theta


@njit(cache=True)
def lumped_pipe_surface(T_L, V_L):
    """Surface torque and hook speed: T_0 = T_L (massless spring), V_0 = V_L (axially rigid)."""
    return T_L, V_L


@njit(cache=True)
def lumped_pipe_twist_step(dt, theta, Omega_0, Omega_L):
    """Twist after a time dt with the speeds held: theta + dt (Omega_0 - Omega_L).

    Exact for piecewise constant speeds, so with Omega_0 constant and Omega_L from the
    BHA's step it reproduces theta = Omega_0 t - Phi_L (2.3, 2.5) at the midpoints.
    """
    return theta + dt * (Omega_0 - Omega_L)


@njit(cache=True)
def midpoint_interval(h_prev, h):
    """Time from the previous step's midpoint to this one's, (h_prev + h)/2 (B.36); the
    first step (h_prev = 0) starts from the initial state: h/2."""
    return 0.5 * (h_prev + h)

"""Lumped drill pipe of chapters 2 and 4: a torsional spring C_p to the top drive, the
hook-load and the submerged weight on the lumped mass, axial damping D (eqs. 2.3, 2.5, 4.28).

The pipe's mass and inertia are lumped into the BHA above the AST (presets), so the pipe
itself is massless: it passes the same signals as the distributed pipe, computed from the
interface state.  Its only state is the twist theta = Phi_0 - Phi_L between the top drive
(angle Phi_0, speed Omega_0) and the interface (Phi_L, Omega_L).

Signals (SI, downward and clockwise positive): inputs V_L, Omega_L (interface velocities),
H_0 (hook-load), Omega_0 (top-drive speed); outputs W_L, T_L (on the BHA), T_0 (surface
torque) and V_0 (hook speed).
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
    """Twist after a step with the speeds held: theta + dt (Omega_0 - Omega_L).

    Exact for piecewise constant speeds, so with Omega_0 constant and Omega_L from the
    BHA's step it reproduces theta = Omega_0 t - Phi_L of the monolithic model.
    """
    return theta + dt * (Omega_0 - Omega_L)

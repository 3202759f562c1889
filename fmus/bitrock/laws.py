"""Bit-rock interface laws: cutting forces and wear-flat bounds (chapters 3-5).

Homogeneous rock (eqs. 5.8, 5.11):

    W_c = a zeta* eps d,   T_c = a^2 eps d / 2,
    W_f in n sigma a l_n g(V_b),   T_f in (1/2) mu a xi W_f Sign(Omega_b),

with d = n d_n the total depth of cut and zeta* = zeta theta_zeta.  A bit crossing from
layer k-1 (upper, subscript u) into layer k (lower, subscript l) with the part r in [0, q]
of its profile in the lower layer (eqs. 3.9, 3.14, 3.17, 3.23 = 4.9, 4.10, 4.13-4.20):

    T_c = a^2 d (eps_u (1 - q^2) + eps_l q^2) / 2,
    W_c = a zeta* d (eps_u (1 - theta_zeta^l) + eps_l theta_zeta^l),
    W_f_max = n a l_n (sigma_u (1 - q) + sigma_l q),
    beta = a xi (mu_u sigma_u (1 - theta_xi^l) + mu_l sigma_l theta_xi^l)
           / (2 (sigma_u (1 - q) + sigma_l q)).

The set-valued wear-flat laws are returned as numbers: the largest contact force
W_f_max (W_f in [0, W_f_max], eq. 4.15) and the friction ratio beta (|T_f| <= beta W_f,
eq. 4.19); the BHA's implicit step realizes W_f and T_f.  Chapter 3 writes the combined
wear-flat length l = n l_n.

The kernels are branch-free arithmetic: they take scalars (the per-step use inside an
njit loop, no allocation) or equal-shape float arrays, and return tuples
(W_c, T_c, W_f_max, beta).  d may have any sign; what a negative depth of cut means
(bit bounce) is for the caller to decide.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .params import BitParams, RockLayer
from .profile import Profile, profile_for, check_profile_height


@njit(cache=True)
def homogeneous_law(d, a, n, l_n, zeta_star, xi, eps, sigma, mu):
    """One layer: W_c, T_c (5.11a, 5.11b), W_f_max = n sigma a l_n (5.8a), beta = mu a xi / 2 (5.8b).

    Returns (W_c, T_c, W_f_max, beta).
    """
    W_c = a * zeta_star * eps * d
    T_c = 0.5 * a * a * eps * d
    W_f_max = n * sigma * a * l_n
    beta = 0.5 * mu * a * xi
    return W_c, T_c, W_f_max, beta


@njit(cache=True)
def transition_law(d, q, thz_l, thx_l, bit, upper, lower):
    """Two layers, upper (u) = k-1 and lower (l) = k, engagement radius q = r_b.

    T_c (3.9 / 4.9), W_c (3.14 / 4.10), W_f_max (3.17 / 4.13, 4.15), beta (3.23 / 4.16, 4.20),
    with thz_l = theta_zeta^l(q) (3.13 / 4.12) and thx_l = theta_xi^l(q) (3.21 / 4.18).
    bit = (a, n, l_n, zeta*, xi) as :class:`BitConstants`; upper, lower = (eps, sigma, mu)
    of the two layers (tuples of numbers: passed by value, no reference counting in a
    compiled caller).  q = 0 is the upper layer's homogeneous law, q = 1 the lower
    layer's.  Returns (W_c, T_c, W_f_max, beta).
    """
    a, n, l_n, zeta_star, xi = bit
    eps_u, sigma_u, mu_u = upper
    eps_l, sigma_l, mu_l = lower
    T_c = 0.5 * a * a * d * (eps_u * (1.0 - q * q) + eps_l * q * q)
    W_c = a * zeta_star * d * (eps_u * (1.0 - thz_l) + eps_l * thz_l)
    sigma_q = sigma_u * (1.0 - q) + sigma_l * q
    W_f_max = n * a * l_n * sigma_q
    beta = 0.5 * a * xi * (mu_u * sigma_u * (1.0 - thx_l) + mu_l * sigma_l * thx_l) / sigma_q
    return W_c, T_c, W_f_max, beta


class InterfaceLaw(NamedTuple):
    """Cutting force and torque, wear-flat force bound and friction ratio (SI units)."""

    W_c: np.ndarray
    T_c: np.ndarray
    W_f_max: np.ndarray
    beta: np.ndarray


class BitConstants(NamedTuple):
    """The bit's scalars entering the kernels: a, n, l_n, zeta* = zeta theta_zeta (3.10), xi (3.19)."""

    a: float
    n: float
    l_n: float
    zeta_star: float
    xi: float


def bit_constants(bit: BitParams, profile: Profile | None = None) -> BitConstants:
    """Kernel scalars of ``bit``; ``profile`` defaults to the one named by ``bit.profile``."""
    profile = profile_for(bit) if profile is None else profile
    check_profile_height(profile, bit)
    return BitConstants(bit.a, float(bit.n), bit.l_n, bit.zeta * profile.theta_zeta, profile.xi)


BIT_B, BIT_A, BIT_N, BIT_L_N, BIT_ZETA_STAR, BIT_XI, BIT_BLADE_ANGLE = range(7)
"""Layout of the bit's constants array c (:func:`bit_array`) that the compiled interface
laws take: bit height b, the :class:`BitConstants` (a, n, l_n, zeta*, xi) and the blade
angle 2 pi / n of the delay model (2.8)."""
N_BIT = 7


def bit_array(bit: BitParams, profile: Profile | None = None) -> np.ndarray:
    """The constants c of ``bit`` in the layout BIT_B .. BIT_BLADE_ANGLE."""
    c = bit_constants(bit, profile)
    return np.array([bit.b, c.a, c.n, c.l_n, c.zeta_star, c.xi, 2.0 * math.pi / c.n])


def _as_arrays(*xs):
    arrs = np.broadcast_arrays(*[np.asarray(x, dtype=float) for x in xs])
    return arrs[0].shape, [np.ascontiguousarray(x).ravel() for x in arrs]


def layer_law(d, bit: BitParams, layer: RockLayer, profile: Profile | None = None) -> InterfaceLaw:
    """Homogeneous law (5.8, 5.11) for depths of cut ``d`` (any shape) in one layer."""
    c = bit_constants(bit, profile)
    shape, (d,) = _as_arrays(d)
    out = homogeneous_law(d, c.a, c.n, c.l_n, c.zeta_star, c.xi,
                          layer.epsilon, layer.sigma, layer.mu)
    return InterfaceLaw(*(np.broadcast_to(x, d.shape).reshape(shape) for x in out))


def two_layer_law(d, u, bit: BitParams, upper: RockLayer, lower: RockLayer,
                  profile: Profile | None = None) -> InterfaceLaw:
    """Transition law (3.9, 3.14, 3.17, 3.23) at depths of cut ``d`` and engagements
    ``u = U/a`` in [0, b/a] (broadcast together); q = f^{-1}(u) from the profile (3.6)."""
    profile = profile_for(bit) if profile is None else profile
    c = bit_constants(bit, profile)
    shape, (d, u) = _as_arrays(d, u)
    q = profile.q_of_u(u)
    out = transition_law(d, q, profile.theta_zeta_l(q), profile.theta_xi_l(q), c,
                         (upper.epsilon, upper.sigma, upper.mu),
                         (lower.epsilon, lower.sigma, lower.mu))
    return InterfaceLaw(*(np.broadcast_to(x, d.shape).reshape(shape) for x in out))

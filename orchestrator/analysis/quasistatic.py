"""Quasi-stationary drilling across two layers: depth of cut, E-S diagram, efficiency (Sec. 3.4).

Constant weight on bit W and steady rotation: W = W_c + W_f with the wear-flat force at
its bound (sliding contact), eq. (3.24).  Everything is vectorized over the engagement
u = U/a in [0, b/a] and the weight W (numpy broadcasting).

Chapter 3 writes the combined wear-flat length l; here l = n l_n of the bit (the
wear-flat force a l sigma of eq. 3.16 equals n sigma a l_n of eq. 5.8a).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from drillcosim.fmus.bitrock.params import BitParams, RockLayer
from drillcosim.fmus.bitrock.profile import Profile, check_profile_height, profile_for
from drillcosim.fmus.common.validation import ParameterError


class ESState(NamedTuple):
    """Quasi-stationary state at (W, u): engagement radius q, depth of cut d [m/rev],
    drilling strength S and MSE E [Pa], cutting point (E_cp, S_cp) [Pa], efficiency eta."""

    u: np.ndarray
    q: np.ndarray
    W: np.ndarray
    d: np.ndarray
    S: np.ndarray
    E: np.ndarray
    E_cp: np.ndarray
    S_cp: np.ndarray
    eta: np.ndarray


@dataclass(frozen=True)
class Transition:
    """A bit crossing from the ``upper`` layer into the ``lower`` one (Sec. 3.2.5, 3.4).

    ``profile`` defaults to the one named by ``bit.profile``; its height must be b/a.
    """

    bit: BitParams
    upper: RockLayer
    lower: RockLayer
    profile: Profile = field(default=None)

    def __post_init__(self):
        if self.profile is None:
            object.__setattr__(self, "profile", profile_for(self.bit))
        check_profile_height(self.profile, self.bit)

    @property
    def l(self) -> float:
        """Combined wear-flat length l = n l_n [m] (Sec. 3.3.2)."""
        return self.bit.n * self.bit.l_n

    @property
    def zeta_star(self) -> float:
        """zeta* = zeta theta_zeta, eq. (3.10)-(3.11)."""
        return self.bit.zeta * self.profile.theta_zeta

    @property
    def beta_nom(self) -> float:
        """beta_nom = xi zeta*, eq. (3.29)."""
        return self.profile.xi * self.zeta_star

    def ratios(self) -> tuple[float, float, float]:
        """g_eps = eps_u/eps_l, g_mu = mu_u/mu_l, g_sigma = sigma_u/sigma_l, eq. (3.30)."""
        up, lo = self.upper, self.lower
        return up.epsilon / lo.epsilon, up.mu / lo.mu, up.sigma / lo.sigma

    def engagement(self, u):
        """q = f^{-1}(u) (3.6), theta_zeta^l(q) (3.13), theta_xi^l(q) (3.21)."""
        q = self.profile.q_of_u(u)
        return q, self.profile.theta_zeta_l(q), self.profile.theta_xi_l(q)

    def wear_flat_force(self, u):
        """W_f = a l (sigma_u (1 - q) + sigma_l q), eq. (3.17)."""
        q = self.profile.q_of_u(u)
        return self.bit.a * self.l * (self.upper.sigma * (1.0 - q) + self.lower.sigma * q)

    def _cutting_stiffness(self, thz_l):
        """a zeta theta_zeta (eps_u (1 - theta_zeta^l) + eps_l theta_zeta^l): W_c / d, eq. (3.14)."""
        return self.bit.a * self.zeta_star * (self.upper.epsilon * (1.0 - thz_l)
                                              + self.lower.epsilon * thz_l)

    def depth_of_cut(self, W, u):
        """d = (W - W_f) / (a zeta* (eps_u (1 - theta_zeta^l) + eps_l theta_zeta^l)), eq. (3.25).

        W must exceed the wear-flat force W_f(u) (3.17), else d <= 0: ParameterError.
        """
        W, u = np.broadcast_arrays(np.asarray(W, dtype=float), np.asarray(u, dtype=float))
        W_f = self.wear_flat_force(u)
        bad = ~(W > W_f)
        if np.any(bad):
            i = np.flatnonzero(bad.ravel())[0]
            raise ParameterError(
                f"W = {float(W.ravel()[i])!r} N is outside the allowed range ({W_f.ravel()[i]:g}, inf) N "
                f"at u = {u.ravel()[i]:g}: W must exceed the wear-flat force "
                f"a l (sigma_u (1 - q) + sigma_l q), else eq. (3.25) gives d <= 0")
        _, thz_l, _ = self.engagement(u)
        return (W - W_f) / self._cutting_stiffness(thz_l)

    def depth_of_cut_sharp(self, W, u):
        """Depth of cut of a sharp bit (W_f = 0) at the cutting point, eq. (3.31)."""
        _, thz_l, _ = self.engagement(u)
        return np.asarray(W, dtype=float) / self._cutting_stiffness(thz_l)

    def cutting_point(self, u):
        """E_cp = eps_u (1 - q^2) + eps_l q^2 (3.32), S_cp = zeta* (eps_u (1 - theta_zeta^l)
        + eps_l theta_zeta^l) (3.33).  Returns (E_cp, S_cp)."""
        q, thz_l, _ = self.engagement(u)
        up, lo = self.upper, self.lower
        E_cp = up.epsilon * (1.0 - q ** 2) + lo.epsilon * q ** 2
        S_cp = self.zeta_star * (up.epsilon * (1.0 - thz_l) + lo.epsilon * thz_l)
        return E_cp, S_cp

    def g_factors(self, u):
        """G_q^c, G_xi^f, G_zeta^c of eq. (3.29).  Returns the three arrays."""
        q, thz_l, thx_l = self.engagement(u)
        g_eps, g_mu, g_sigma = self.ratios()
        G_qc = g_eps * (1.0 - q ** 2) + q ** 2
        G_xif = (g_mu * g_sigma * (1.0 - thx_l) + thx_l) / (g_sigma * (1.0 - q) + q)
        G_zetac = g_eps * (1.0 - thz_l) + thz_l
        return G_qc, G_xif, G_zetac

    def mse(self, S, u):
        """Friction line E(S; u) = (G_q^c - beta_nom mu_l G_xi^f G_zeta^c) eps_l
        + mu_l xi G_xi^f S, eq. (3.28)."""
        G_qc, G_xif, G_zetac = self.g_factors(u)
        lo = self.lower
        return ((G_qc - self.beta_nom * lo.mu * G_xif * G_zetac) * lo.epsilon
                + lo.mu * self.profile.xi * G_xif * np.asarray(S, dtype=float))

    def state(self, W, u) -> ESState:
        """d (3.25), S = W/(a d) (3.27), E (3.28), cutting point (3.32, 3.33), eta = E_cp/E (3.34)."""
        W, u = np.broadcast_arrays(np.asarray(W, dtype=float), np.asarray(u, dtype=float))
        d = self.depth_of_cut(W, u)
        S = W / (self.bit.a * d)
        E = self.mse(S, u)
        E_cp, S_cp = self.cutting_point(u)
        return ESState(u, self.profile.q_of_u(u), W, d, S, E, E_cp, S_cp, E_cp / E)

    def efficiency(self, W, u):
        """Drilling efficiency eta = E_cp / E, eq. (3.34)."""
        return self.state(W, u).eta

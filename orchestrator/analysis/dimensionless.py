"""Dimensionless groups of the lumped models: Table 2.1 (chapter 2) and Table B.1 (chapter 4).

Both are computed from the SI parameters of a :class:`drillcosim.presets.SystemParams`
with a lumped pipe (C_p, D) and the pipe's mass and inertia lumped above the AST:
M_tot = M_a + M_b, I_tot = I_a + I_b (2.27).  The definitions are the tables' own.
"""
from __future__ import annotations

import math

from drillcosim.fmus.bitrock.laws import bit_constants


def _common(s) -> dict:
    """Groups that Tables 2.1 and B.1 define alike (t*, m*, iota, gamma, gamma_phi1/2, eta_b, gamma_b)."""
    bha, C_p, D = s.bha, s.pipe.C_p, s.pipe.D
    M, I = bha.M_a + bha.M_b, bha.I_a + bha.I_b
    t_star = math.sqrt(I / C_p)                                   # (2.27)
    return {
        "t_star": t_star,
        "m_star": bha.M_a / M,
        "iota": bha.I_a / I,
        "gamma": D / M * t_star,
        "gamma_phi1": bha.D_phi_a / math.sqrt(I * C_p),
        "gamma_phi2": bha.D_phi_b / math.sqrt(I * C_p),
        "kappa": I / (bha.alpha ** 2 * M),
        "eta_b": math.sqrt(bha.K_b * I / (M * C_p)),
        "gamma_b": bha.D_b / M * t_star,
    }


def table_2_1(s) -> dict:
    """Table 2.1 from a chapter-2 system (homogeneous rock, flat-bit laws 2.6 and 2.12).

    lambda is n a^2 sigma l_n / (2 zeta C_p): the table's formula omits n, but its value
    16.15 needs it (docs/parameters.md, chapter 2).  L* in metres.
    """
    bit, rock = s.bitrock.bit, s.bitrock.layers[0]
    C_p = s.pipe.C_p
    M, I = s.bha.M_a + s.bha.M_b, s.bha.I_a + s.bha.I_b
    xi = bit_constants(bit).xi
    L_star = 2.0 * C_p / (rock.epsilon * bit.a ** 2)
    g = _common(s)
    g.update({
        "L_star": L_star,
        "psi": I * bit.a * rock.epsilon * bit.zeta / (M * C_p),
        "chi": 2.0 * bit.zeta * s.stabilizer.R / bit.a,
        "lambda": bit.n * bit.a ** 2 * rock.sigma * bit.l_n / (2.0 * bit.zeta * C_p),
        "beta": rock.mu * xi * bit.zeta,
        "nu": s.bha.alpha * g["kappa"] / L_star,
    })
    return g


def table_b_1(s) -> dict:
    """Table B.1 from a chapter-4 system: L* and psi_bar with eps_bar = mean eps of the layers.

    The BM torsional damping is D_phi = D_phi_a + D_phi_b (5.18 lumping).  L* in metres
    (the table prints 0.82, in mm).
    """
    bit = s.bitrock.bit
    C_p = s.pipe.C_p
    M, I = s.bha.M_a + s.bha.M_b, s.bha.I_a + s.bha.I_b
    kc = bit_constants(bit)
    eps = sorted({layer.epsilon for layer in s.bitrock.layers})
    eps_bar = sum(eps) / len(eps)                     # average of the soft and hard layers
    L_star = 2.0 * C_p / (eps_bar * bit.a ** 2)
    g = _common(s)
    g.update({
        "L_star": L_star,
        "gamma_phi": (s.bha.D_phi_a + s.bha.D_phi_b) / math.sqrt(I * C_p),
        "psi_bar": bit.a * I * kc.zeta_star * eps_bar / (C_p * M),
        "beta_nom": kc.xi * kc.zeta_star,
        "nu": g["kappa"] * s.bha.alpha / L_star,
    })
    return g

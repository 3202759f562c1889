"""Performance indicators over a steady-state window (Sec. 5.4, eqs. 5.47-5.49).

All functions take time series sampled on a uniform grid (the macro grid of a run) and
average over the samples with t >= t_start (the steady-state window), or over the samples
of a mask (:func:`masked_kpis`).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from drillcosim.fmus.common.validation import ParameterError


@dataclass(frozen=True)
class KPIs:
    """Averaged steady-state indicators of one run (chapter 5)."""

    rop: float            # <V_b> [m/s], averaged rate of penetration
    doc: float            # <d> [m], averaged total depth of cut per revolution
    efficiency: float     # eta = <T_c> / (<T_c> + <T_f>)   (5.47)
    contact_ratio: float  # <W_f> / (<W_c> + <W_f>)          (5.48)
    toi_ratio: float      # (max T_L - min T_L) / <T_L>       (5.49)
    mse: float            # <T_b Omega_b> / (pi a^2 <V_b>) [Pa], mechanical specific energy
    omega_b: float        # <Omega_b> [rad/s]

    def as_dict(self) -> dict:
        return asdict(self)


def window(t: np.ndarray, t_start: float) -> np.ndarray:
    """Boolean mask of the averaging window t >= t_start (at least two samples)."""
    mask = np.asarray(t) >= t_start - 1e-12 * max(1.0, abs(t_start))
    if mask.sum() < 2:
        raise ParameterError(f"t_start = {t_start!r} s leaves fewer than two samples; allowed "
                             f"range [{t[0]:g}, {t[-2]:g}] s")
    return mask


def compute_kpis(t, V_b, Omega_b, d, W_c, W_f, T_c, T_f, T_L, a: float, t_start: float) -> KPIs:
    """KPIs (5.47-5.49) and MSE from a run's time series, averaged over t >= t_start."""
    return masked_kpis(window(t, t_start), V_b, Omega_b, d, W_c, W_f, T_c, T_f, T_L, a)


def masked_kpis(m, V_b, Omega_b, d, W_c, W_f, T_c, T_f, T_L, a: float) -> KPIs:
    """KPIs (5.47-5.49) and MSE averaged over the samples selected by the boolean mask m
    (the steady-state window, or the time the bit spends in one layer,
    :mod:`drillcosim.analysis.layer_kpis`).

    MSE is the work of the torque on bit per unit volume of rock removed:
    E = <T_b Omega_b> / (pi a^2 <V_b>), which for steady drilling equals 2 T / (a^2 d) (3.26).
    """
    mean = lambda x: float(np.mean(np.asarray(x)[m]))
    Tc, Tf, Wc, Wf, TL = mean(T_c), mean(T_f), mean(W_c), mean(W_f), mean(T_L)
    TL_w = np.asarray(T_L)[m]
    rop = mean(V_b)
    power = mean((np.asarray(T_c) + np.asarray(T_f)) * np.asarray(Omega_b))
    mse = power / (math.pi * a * a * rop) if rop > 0 else math.inf
    return KPIs(rop=rop, doc=mean(d), efficiency=Tc / (Tc + Tf), contact_ratio=Wf / (Wc + Wf),
                toi_ratio=float(TL_w.max() - TL_w.min()) / TL, mse=mse, omega_b=mean(Omega_b))

"""Torsional KPIs of a chapter-5 run: stick-slip severity at the bit and the fluctuation of
the surface torque, the quantities a rig's speed controller acts on."""
from __future__ import annotations

import numpy as np

from drillcosim.analysis.kpis import window
from drillcosim.cosim.records import RunResult

STICK_TOL = 1e-3
"""Chosen: the bit counts as stuck while Omega_b <= STICK_TOL Omega_0.  In stick the
wear-flat prox cancels the free angular velocity to round-off, many decades below; a
slip phase of the stick-slip cycle sweeps from 0 to the order of Omega_0 and beyond, so a
threshold of 0.1 % of the set speed separates the two without counting the slip."""


def torsional_kpis(result: RunResult, Omega_0: float, t_start: float) -> dict:
    """Over the window t >= t_start (:func:`drillcosim.analysis.kpis.window`):

    - ``torsional_stick``: share of the samples with Omega_b <= STICK_TOL Omega_0 (backward
      rotation counts as stuck: the runs report it apart);
    - ``omega_b_peak``: max Omega_b / Omega_0, 1 for steady drilling, about 2 or more in
      full stick-slip;
    - ``t0_fluctuation``: peak-to-peak of the surface torque T_0 over its mean, the
      torque the rig feels (0 at a steady state).

    Omega_0 [rad/s] is the rig's speed set-point (the prescribed speed without a top drive).
    """
    m = window(result.time, t_start)
    Omega_b = result.values["bha.Omega_b"][m]
    T_0 = result.values["pipe.T_0"][m]
    return dict(torsional_stick=float(np.mean(Omega_b <= STICK_TOL * Omega_0)),
                omega_b_peak=float(Omega_b.max() / Omega_0),
                t0_fluctuation=float(np.ptp(T_0) / np.mean(T_0)))

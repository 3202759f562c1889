"""Parameters of the lumped drill-pipe variant of chapters 2 and 4 (eqs. 2.3, 4.28)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..common.validation import Validated, param

# Table B.3 drill pipe: C_p = G J_p / L_p with J_p = pi/2 (r_po^4 - r_pi^4).
_J_P = 0.5 * math.pi * (0.067 ** 4 - 0.056 ** 4)
_C_P = 77e9 * _J_P / 1500.0


@dataclass(frozen=True)
class LumpedPipeParams(Validated):
    """Drill pipe as the torsional spring C_p to the top drive (Omega_0 t) with axial damping D.

    The pipe's mass and inertia are lumped into the BHA above the AST, as chapters 2 and 4
    do (M_a = M_p + M_hp, I_a = I_tot - I_b); the submerged string weight W_s and the
    hook-load act on that lumped mass: the weight on bit at steady state is W_0 = W_s - H_0.
    """

    C_p: float = param(_C_P, "N m/rad", "Table B.3: G J_p / L_p = 831.87", lo=0.0, lo_open=True, hi=1e8,
                       bounds="chosen: 10^5 times Table B.3's G J_p / L_p")
    D: float = param(1035.0, "N s/m", "Table B.3 (axial damping, lumped models)", lo=0.0, hi=1e8,
                     bounds="chosen: 10^5 times Table B.3's value")
    W_s: float = param(601e3, "N", "docs/parameters.md, chapter 2: B_F M_tot g with "
                       "B_F = 0.85 (chosen: mud of 1200 kg/m3)", lo=0.0, lo_open=True, hi=1e8,
                       bounds="chosen: 10^4 t of string")

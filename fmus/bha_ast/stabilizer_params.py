"""Parameters of the stabilizer/borehole spatial Coulomb friction of chapter 2 (2.18-2.26)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..common.validation import Validated, param

# Table B.3: heavy pipe and BHA below the AST, rho pi (r_hpo^2 - r_hpi^2) (L_hp + L_b).
_M_BHA = 8000.0 * math.pi * (0.083 ** 2 - 0.038 ** 2) * (113.1 + 40.9)


@dataclass(frozen=True)
class StabilizerParams(Validated):
    """Disc-shaped friction reservoir of radius mu_w F_N, F_N = B_F M_BHA g sin(Theta).

    A share Delta of it acts above the AST and 1 - Delta below (2.22-2.23). Off when Theta = 0.
    """

    Theta: float = param(0.0, "rad", "Sec. 2.3: inclination in {0, 45, 90} deg",
                         lo=0.0, hi=math.pi / 2)
    Delta: float = param(0.0, "-", "Sec. 2.3: Delta in {0, 1}", lo=0.0, hi=1.0)
    mu_w: float = param(0.3, "-", "chosen: typical steel/rock wall friction (not printed)", lo=0.0, hi=5.0,
                        bounds="chosen: steel-rock friction coefficients are below about 1")
    R: float = param(0.0829, "m", "docs/parameters.md, chapter 2: chi = 2 zeta R / a = 0.96 (Table 2.1)",
                     lo=0.0, lo_open=True, hi=0.5,
                     bounds="chosen: inside a hole of at most 1 m diameter")
    B_F: float = param(0.85, "-", "docs/parameters.md, chapter 2: chosen, mud of 1200 kg/m3 (2.20)",
                       lo=0.0, hi=1.0)
    M_BHA: float = param(_M_BHA, "kg", "Table B.3: M_hp + M_b = 21.08 t, the BHA resting on the "
                         "wall in (2.19); the lumped drill pipe is not part of it",
                         lo=0.0, lo_open=True, hi=1e6,
                         bounds="chosen: at most 1000 t of BHA")

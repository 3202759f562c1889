"""Parameters of the lumped BHA: BM (5.18) or AST (5.22-5.24), and its implicit solver."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..common.validation import Validated, param

MODELS = ("BM", "AST")


@dataclass(frozen=True)
class BHAParams(Validated):
    """Lumped BHA (Table B.3; chapter 5: M_a = M_hp, I_a = I_hp above the AST).

    BM lumps everything: M = M_a + M_b, I = I_a + I_b, D_phi = D_phi_a + D_phi_b (5.18).
    AST: spring K_b, damper D_b and helical spline alpha = r_sp tan(beta) (5.24).
    """

    model: str = param("AST", "-", "chapter 5 compares BM and AST", choices=MODELS)
    M_a: float = param(1.548e4, "kg", "Table B.3 (heavy pipe, rho pi (ro^2-ri^2) L_hp)", lo=0.0, lo_open=True, hi=1e6,
                       bounds="chosen: at most 1000 t of BHA")
    I_a: float = param(64.49, "kg m2", "Table B.3 (heavy pipe)", lo=0.0, lo_open=True, hi=1e5,
                       bounds="chosen: 1000 t at 0.5 m radius")
    M_b: float = param(5.597e3, "kg", "Table B.3 (BHA below AST)", lo=0.0, lo_open=True, hi=1e6,
                       bounds="chosen: at most 1000 t of BHA")
    I_b: float = param(23.32, "kg m2", "Table B.3 (BHA below AST)", lo=0.0, lo_open=True, hi=1e5,
                       bounds="chosen: 1000 t at 0.5 m radius")
    D_phi_a: float = param(0.0765, "N m s/rad", "Table B.3", lo=0.0, hi=1e5,
                           bounds="chosen: 10^6 times Table B.3's value")
    D_phi_b: float = param(0.00275, "N m s/rad", "Table B.3", lo=0.0, hi=1e5,
                           bounds="chosen: 10^6 times Table B.3's value")
    K_b: float = param(1522.5e3, "N/m", "Table B.3 (standard AST design)", lo=0.0, lo_open=True, hi=1e9,
                       bounds="chosen: ten times the axial stiffness E A / L of the 40.9 m BHA steel itself (8.4e7 N/m): a stiffer tool is no spring, and the explicit spring force of (5.37) needs sqrt(K_b / M_b) dt < 2")
    D_b: float = param(72e3, "N s/m", "Table B.3", lo=0.0, hi=1e8,
                       bounds="chosen: 1000 times Table B.3's value")
    r_sp: float = param(0.064, "m", "Table B.3 (spline radius)", lo=0.0, lo_open=True, hi=0.5,
                        bounds="chosen: inside a bit of at most 1 m diameter")
    beta: float = param(math.pi / 4, "rad", "Table B.3 (lead angle 45 deg, standard design)",
                        lo=0.0, hi=math.pi / 2, lo_open=True, hi_open=True)
    g: float = param(9.81, "m/s2", "chosen: standard gravity", lo=0.0, hi=30.0,
                     bounds="chosen: Earth's gravity, or zero for tests")
    prox_tol: float = param(1e-12, "-", "chosen: relative change of the prox fixed point", lo=0.0, lo_open=True, hi=1e-3,
                            bounds="chosen: a looser prox is no solution of (5.40)")
    prox_max_iter: int = param(200, "-", "chosen: iteration budget of the JOR prox (5.40-5.41)", lo=1, hi=100000,
                               bounds="chosen: bounds the work of one step")

    @property
    def alpha(self) -> float:
        """Spline lead over 2 pi: alpha = p_sp / (2 pi) = r_sp tan(beta) [m/rad] (5.24)."""
        return self.r_sp * math.tan(self.beta)

    @property
    def M(self) -> float:
        """BM total mass M = M_a + M_b [kg] (5.18a)."""
        return self.M_a + self.M_b

    @property
    def I(self) -> float:
        """BM total inertia I = I_a + I_b [kg m2] (5.18a)."""
        return self.I_a + self.I_b

    @property
    def gravity_loads(self) -> tuple[float, ...]:
        """The weights the chapter-5 BHA carries itself [N]: BM (M g,) = W_g (5.18b); AST
        (M_a g, M_b g) above and below the tool (5.22b, C.12)."""
        if self.model == "BM":
            return (self.M * self.g,)
        return (self.M_a * self.g, self.M_b * self.g)

    @property
    def D_phi(self) -> float:
        """BM torsional damping D_phi = D_phi_a + D_phi_b [N m s/rad] (5.18b)."""
        return self.D_phi_a + self.D_phi_b

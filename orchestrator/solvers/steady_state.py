"""Steady drilling state of the distributed BM and AST models, Appendix C.1 (C.1-C.12).

Signs as in chapter 5: downward and clockwise positive, W and T compressive / driving
positive at the pipe-BHA interface (5.21).  Without vibrations V_L = V_b = V_0 and
Omega_L = Omega_b = Omega_0, the wear flat is fully mobilized (W_f0 = n sigma a l_n,
T_f0 = mu a xi W_f0 / 2, eq. 5.8) and the depth of cut per blade is d_n0 = 2 pi V_0 /
(n Omega_0) (C.5).  The steady pipe (5.2b with W(0) = -H_0, 5.5a) gives the interface
force W_L0 = -H_0 - k_a rho A V_0 L, a tension; the BHA balance (5.18b / 5.22b) gives
W_L0 = W_b0 - W_g.  (C.1 and C.6 write W_L0 with the opposite, tension-positive sign;
C.7 is consistent with the signs used here.)  Together they give

    V_0 = (W_g - H_0 - W_f0) / (2 pi K_a / Omega_0 + k_a rho A L),  K_a = a zeta* eps,

(C.7; C.12 with W_g = W_ag + W_bg for AST).  C.7 prints K_a = a zeta eps, but the
cutting law (5.11a) is W_c = a zeta* eps d with zeta* = zeta theta_zeta (5.12): with
zeta the state would not balance the laws, so zeta* is used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from drillcosim.fmus.bha_ast.params import BHAParams
from drillcosim.fmus.bitrock.laws import bit_constants, homogeneous_law
from drillcosim.fmus.bitrock.params import BitRockParams
from drillcosim.fmus.common.validation import ParameterError, check_range
from drillcosim.fmus.drillpipe.params import DrillPipeParams, RigInputs


@dataclass(frozen=True)
class SteadyState:
    """The steady state of Appendix C.1 (SI units).

    V_0 [m/s], Omega_0 [rad/s]: bit and interface velocities (C.7 / C.12);
    d_n0 [m]: depth of cut per blade (C.5); W_c0, T_c0: cutting force / torque (5.11);
    W_f0, T_f0: wear-flat force / torque, fully mobilized (5.8), f_ratio = T_f0 / W_f0;
    W_b0, T_b0: weight / torque on bit (C.3, C.4); W_L0, T_L0: force / torque of the pipe
    on the BHA (C.1-C.2 / C.8-C.9, signs as in 5.21); T_00: surface torque
    T_L0 + k_t rho J Omega_0 L; U_L0, Phi_L0: interface positions for U_b = Phi_b = 0
    (AST: C.10, C.11; BM: 0, eq. 5.19).
    """

    model: str
    V_0: float
    Omega_0: float
    d_n0: float
    W_c0: float
    T_c0: float
    W_f0: float
    T_f0: float
    f_ratio: float
    W_b0: float
    T_b0: float
    W_L0: float
    T_L0: float
    T_00: float
    U_L0: float
    Phi_L0: float

    def bha_state(self) -> dict:
        """Initial state of :class:`drillcosim.fmus.bha_ast.stepper.BHAStepper` at this steady state."""
        return dict(U_b=0.0, Phi_b=0.0, V_b=self.V_0, Omega_b=self.Omega_0, U_L=self.U_L0,
                    V_L=self.V_0, W_f=self.W_f0, T_f=self.T_f0)


def steady_state(pipe: DrillPipeParams, bha: BHAParams, bitrock: BitRockParams,
                 rig: RigInputs) -> SteadyState:
    """Steady state (C.1-C.12) for ``bha.model`` in the first rock layer of ``bitrock``.

    Raises ParameterError naming H_0 when the hook-load leaves the bit off bottom
    (V_0 <= 0, i.e. H_0 >= W_g - W_f0).
    """
    bit = bitrock.bit
    layer = bitrock.layers[0]
    c = bit_constants(bit)
    Omega_0 = rig.Omega_0
    W_g = bha.M * bha.g  # BM: M g (5.18); AST: W_ag + W_bg (C.12)
    _, _, W_f0, f_ratio = homogeneous_law(0.0, c.a, c.n, c.l_n, c.zeta_star, c.xi,
                                          layer.epsilon, layer.sigma, layer.mu)
    try:
        check_range("RigInputs.H_0", rig.H_0, 0.0, W_g - W_f0, hi_open=True)
    except ParameterError as err:
        raise ParameterError(f"{err} (W_g - W_f0 for this BHA and rock): a larger hook-load "
                             f"lifts the bit off bottom, V_0 <= 0 in (C.7 / C.12)") from None
    K_a = bit.a * c.zeta_star * layer.epsilon
    axial_pipe_damping = pipe.k_a * pipe.rho * pipe.A * pipe.L
    V_0 = (W_g - rig.H_0 - W_f0) / (2.0 * math.pi * K_a / Omega_0 + axial_pipe_damping)
    d_n0 = 2.0 * math.pi * V_0 / (bit.n * Omega_0)
    W_c0, T_c0, _, _ = homogeneous_law(bit.n * d_n0, c.a, c.n, c.l_n, c.zeta_star, c.xi,
                                       layer.epsilon, layer.sigma, layer.mu)
    T_f0 = f_ratio * W_f0
    W_b0 = W_c0 + W_f0
    T_b0 = T_c0 + T_f0
    W_L0 = -rig.H_0 - axial_pipe_damping * V_0
    T_L0 = T_b0 + bha.D_phi * Omega_0
    T_00 = T_L0 + pipe.k_t * pipe.rho * pipe.J * Omega_0 * pipe.L
    if bha.model == "AST":
        U_L0 = (W_b0 - bha.M_b * bha.g + (T_L0 - bha.D_phi_a * Omega_0) / bha.alpha) / bha.K_b
        Phi_L0 = U_L0 / bha.alpha
    else:
        U_L0 = Phi_L0 = 0.0
    return SteadyState(bha.model, V_0, Omega_0, d_n0, W_c0, T_c0, W_f0, T_f0, f_ratio, W_b0,
                       T_b0, W_L0, T_L0, T_00, U_L0, Phi_L0)

"""The bit-rock component: depth of cut (transport PDE or delay) and the interface laws.

One step of the component, as the monolithic solver and the FMU both run it:

1. advance the depth-of-cut model with the bit kinematics V_b, Omega_b (and U_b, Phi_b)
   held over the step: the cut surface (5.13-5.16, scheme 5.44) or the state-dependent
   delay (2.7-2.8 / 4.5-4.6);
2. evaluate the interface law at the bit position U_b in the layered formation (4.8-4.20;
   one layer is the homogeneous law 5.8, 5.11) with d = n d_n: cutting force and torque
   W_c, T_c and the wear-flat bounds W_f_max, f_ratio that the BHA's implicit step uses.

Bit bounce (d_n < 0 beyond round-off, :func:`in_bounce`; the blade above the rock,
Sec. 2.2.2 "total loss of contact"):
the blade touches no rock, so the cutting law and the wear-flat bound are both zero:
W_c = T_c = W_f_max = 0.  This is the law of a lost contact, not a clamp of the state:
the cut surface keeps its negative d_n, and the steps spent in bounce are counted.

Delay model (chapters 2 and 4), as Algorithm B.1 and the monolithic lumped solver
(:mod:`orchestrator.lumped`) run it: the bit's state is sampled at the midpoint of the
step, t^M = t + dt/2, U_b^M = U_b + V_b dt/2, Phi_b^M = Phi_b + Omega_b dt/2 (B.36), and
the law is evaluated at U_b^M.  Backward rotation (the bit more than LAG_TOL behind its
cut front, :func:`behind_cut_front`), which the laws 2.6 / 4.9 exclude, is handled by one
of BACKWARD_MODES: "stop" (the caller refuses the step) or "no_cut" (no cutting force
and torque while behind the cut front, :func:`delay_law`; the wear-flat law unchanged).
"""
from __future__ import annotations

import math

from numba import njit

from fmus.bitrock.delay import DelayHistory
from fmus.bitrock.formation import Formation, formation_law
from fmus.bitrock.laws import bit_constants
from fmus.bitrock.params import BitRockParams
from fmus.bitrock.profile import profile_for
from fmus.bitrock.transport import CutSurface
from fmus.common.validation import check_choice


LAG_TOL = 1e-6
"""Angle [rad] the bit must be behind its cut front to count as rotating backwards: far
above the round-off of a torsional stick (~1e-17 rad/s), far below a blade angle."""

BACKWARD_MODES = ("stop", "no_cut")

BOUNCE_TOL = 1e-9
"""Depth of cut d [m] below -BOUNCE_TOL counts as bit bounce: far above the drift of an
axial stick (the bit's velocity is zero to the prox tolerance, ~1e-14 m/s, so d ~ -1e-14 m
over a delay), far below a depth of cut (nominal ~1 mm)."""


@njit(cache=True, inline="always")
def in_bounce(d):
    """Bit bounce: the blades above the rock, d < -BOUNCE_TOL (Sec. 2.2.2, lost contact)."""
    return d < -BOUNCE_TOL


@njit(cache=True, inline="always")
def behind_cut_front(lag):
    """The bit turns backwards: it is more than LAG_TOL behind the furthest angle reached
    (the lag of :func:`fmus.bitrock.delay.delay_step`; excluded by the laws 2.6 / 4.9)."""
    return lag > LAG_TOL


@njit(cache=True, inline="always")
def contact_rules(d, lag, no_cut, W_c, T_c, W_f_max):
    """The law's values where the blades do not cut: bit bounce (:func:`in_bounce`, lost
    contact: no cutting force and no wear-flat bound, module doc) and, with ``no_cut``, the bit behind
    its cut front (no cutting force, the wear-flat law kept).  Returns (W_c, T_c, W_f_max)."""
    if in_bounce(d):
        return 0.0, 0.0, 0.0
    if no_cut and behind_cut_front(lag):
        return 0.0, 0.0, W_f_max
    return W_c, T_c, W_f_max


@njit(cache=True)
def interface_law(U_b, d, L, eps, sigma, mu, b, a, n, l_n, zeta_star, xi, u_tab, thz_tab,
                  thx_tab):
    """W_c, T_c, W_f_max, f_ratio, k*, Z_b at bit position U_b and total depth of cut d.

    :func:`~fmus.bitrock.formation.formation_law` (4.8-4.20) while the bit cuts;
    zero cutting force and wear-flat bound in bit bounce (:func:`contact_rules`).
    """
    W_c, T_c, W_f_max, f_ratio, k, Z_b = formation_law(U_b, d, L, eps, sigma, mu, b, a, n, l_n,
                                                        zeta_star, xi, u_tab, thz_tab, thx_tab)
    W_c, T_c, W_f_max = contact_rules(d, 0.0, False, W_c, T_c, W_f_max)
    return W_c, T_c, W_f_max, f_ratio, k, Z_b


@njit(cache=True)
def delay_law(U_b, d, lag, no_cut, L, eps, sigma, mu, b, a, n, l_n, zeta_star, xi, u_tab,
              thz_tab, thx_tab):
    """:func:`interface_law` under the delay model (2.7-2.8): with ``no_cut`` the blades cut
    nothing while the bit is behind its cut front (W_c = T_c = 0, the wear-flat law kept).

    The monolithic lumped loop makes the same two calls inline: a call level with array
    arguments costs numba about as much as the law itself (~0.1 us)."""
    W_c, T_c, W_f_max, f_ratio, k, Z_b = formation_law(U_b, d, L, eps, sigma, mu, b, a, n, l_n,
                                                        zeta_star, xi, u_tab, thz_tab, thx_tab)
    W_c, T_c, W_f_max = contact_rules(d, lag, no_cut, W_c, T_c, W_f_max)
    return W_c, T_c, W_f_max, f_ratio, k, Z_b


class BitRockStepper:
    """Depth-of-cut model + interface law of one bit in one formation (module doc).

    Initialised at steady drilling with depth of cut per blade d_n0 = 2 pi V_0 / (n Omega_0)
    (C.5), the bit at depth U_0 (delay model: the steady history ends at U_b = U_0,
    Phi_b = 0 at t0).  ``step(dt, V_b, Omega_b, U_b, Phi_b)`` advances the depth-of-cut
    model and evaluates the law; ``report(W_f, T_f)`` gives what the BHA realized back as
    W_b, T_b (5.7).  Time is t0 + k dt from an integer counter.  ``backward``: one of
    BACKWARD_MODES (delay model only; with "stop" the caller checks :attr:`backward_stop`).
    """

    component = "bitrock"

    def __init__(self, params: BitRockParams, V_0: float, Omega_0: float, t0: float = 0.0,
                 U_0: float = 0.0, backward: str = "stop"):
        check_choice("BitRockStepper.backward", backward, BACKWARD_MODES)
        self.params = params
        self.no_cut = backward == "no_cut"
        self.lag = 0.0
        self.t_n = 2.0 * math.pi / (params.bit.n * Omega_0)
        bit = params.bit
        profile = profile_for(bit)
        self.consts = bit_constants(bit, profile)
        self.table = profile.table()
        self.formation = Formation.from_params(params).arrays()
        self.b = bit.b
        d_n0 = 2.0 * math.pi * V_0 / (bit.n * Omega_0)
        if params.doc_model == "transport":
            self.cut = CutSurface(params.n_theta, bit.n, d_n0)
            self.delay = None
        else:
            self.cut = None
            self.delay = DelayHistory(bit.n, Omega_0, V_0, t_0=t0, u_0=U_0)
        self.t0 = float(t0)
        self.k = 0
        self.dt = 0.0
        self.n_bounce_steps = 0
        self.d_n = d_n0
        self._evaluate(U_0)

    @property
    def t(self) -> float:
        return self.t0 + self.k * self.dt

    def _evaluate(self, U_b: float) -> None:
        c, f, tab = self.consts, self.formation, self.table
        self.d = c.n * self.d_n
        (self.W_c, self.T_c, self.W_f_max, self.f_ratio, self.layer, self.Z_b) = delay_law(
            U_b, self.d, self.lag, self.no_cut, f.L, f.eps, f.sigma, f.mu, self.b, c.a, c.n,
            c.l_n, c.zeta_star, c.xi, tab.u_tab, tab.thz_tab, tab.thx_tab)

    @property
    def backward_stop(self) -> bool:
        """Mode "stop" and the bit behind its cut front: the step must be refused."""
        return not self.no_cut and behind_cut_front(self.lag)

    def step(self, dt: float, V_b: float, Omega_b: float, U_b: float, Phi_b: float = 0.0) -> None:
        """Advance the depth of cut over dt with the bit kinematics held, then the law.

        U_b, Phi_b are the bit's position and angle at the start of the step (the delay
        model samples the midpoint, see the module doc)."""
        if dt != self.dt:
            self.t0, self.k, self.dt = self.t, 0, dt
        if self.cut is not None:
            self.cut.step(V_b, Omega_b, dt)
            self.d_n = self.cut.d_n
        else:
            U_b = U_b + 0.5 * dt * V_b
            self.t_n, self.d_n = self.delay.step(self.t0 + (self.k + 0.5) * dt,
                                                 Phi_b + 0.5 * dt * Omega_b, U_b)
            self.lag = self.delay.lag
        self.k += 1
        self.n_bounce_steps += in_bounce(self.consts.n * self.d_n)
        self._evaluate(U_b)

    def report(self, W_f: float, T_f: float):
        """W_b, T_b (5.7) of the realized contact and the MSE E = 2 T_b / (a^2 d) (3.26).

        E is the specific energy of the current depth of cut; it is reported as 0 while
        the bit does not cut (d <= 0), where (3.26) has no value.
        """
        W_b, T_b = self.W_c + W_f, self.T_c + T_f
        a = self.consts.a
        mse = 2.0 * T_b / (a * a * self.d) if self.d > 0.0 else 0.0
        return W_b, T_b, mse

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
the cut surface keeps its negative d_n and the rock the blades flew over
(:mod:`~drillcosim.fmus.bitrock.transport`, regimes (a) and (c)), and the steps spent in
bounce are counted.  Bit bounce is a regime of the model (as in Depouhon and Detournay,
J. Sound Vib. 2014, where the interface forces vanish while the bit is off bottom), not a
failure; the thesis does not analyse it (Sec. 2.2.2), so runs report how much of it they
contain.

Landing law.  No impact law is added to the interface law, because the interface law
already is one: the wear-flat reaction is bounded by the contact strength,
W_f <= W_f_max = n sigma a l_n (5.8a, 5.41a; Detournay and Defourny, Int. J. Rock Mech.
1992), and the cutting force grows from zero with the depth of cut (5.11a).  A landing
BHA is decelerated by W_f = W_f_max (g(V_b) = 1 while it moves down) plus W_c, both
finite: no impulse, and the BHA stops at a finite depth with no rebound from the
wear-flat, a perfectly plastic landing (restitution 0).  A rigid unilateral contact with
Newton's restitution law (Moreau, CISM Courses 302, 1988) would need an unbounded contact
force, which the bounded set C_a of (5.41a) excludes; with n sigma a l_n as its bound the
rock yields under the wear-flat instead.  Contact resumes at the first step whose d >= -BOUNCE_TOL
(an O(dt) event location, as the rest of the first-order scheme); the BHA's Moreau step
(5.36-5.41) then realizes W_f in [0, W_f_max] as in drilling.  In torsional stick the
cutting contact stays mobilized (Sec. 2.2.2), so a BHA landing without turning meets
W_c = a zeta* eps n p at penetration p and stops at p_s = delta + sqrt(delta^2 + M V_i^2
/ k_c), delta = (F - W_f_max) / k_c, k_c = a zeta* eps n, for a driving force F and an
impact speed V_i (``tests/system/test_bit_bounce.py``).

Delay model (chapters 2 and 4), as Algorithm B.1 and the monolithic lumped solver
(:mod:`drillcosim.solvers.lumped`) run it: the bit's state is sampled at the midpoint of the
step, t^M = t + dt/2, U_b^M = U_b + V_b dt/2, Phi_b^M = Phi_b + Omega_b dt/2 (B.36), and
the law is evaluated at U_b^M.  Backward rotation (the bit more than LAG_TOL behind its
cut front, :func:`behind_cut_front`), which the laws 2.6 / 4.9 exclude, is handled by one
of BACKWARD_MODES: "stop" (the caller refuses the step) or "no_cut" (no cutting force
and torque while behind the cut front, :func:`delay_law`; the wear-flat law unchanged).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .delay import DelayHistory, delay_step
from .formation import Formation, formation_law
from .laws import BIT_A, BIT_BLADE_ANGLE, BIT_N, bit_array, bit_constants
from .params import BitRockParams
from .profile import profile_for
from .transport import (CutSurface, SubstepBoundError, depth_of_cut_per_blade, too_fast_message,
                        transport_step)
from ..common.state import StateFields
from ..common.validation import check_choice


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
    (the lag of :func:`drillcosim.fmus.bitrock.delay.delay_step`; excluded by the laws 2.6 / 4.9)."""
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


@njit(cache=True, inline="always")
def interface_law(U_b, d, rows, c, tab):
    """W_c, T_c, W_f_max, f_ratio, k*, Z_b at bit position U_b and total depth of cut d.

    :func:`~drillcosim.fmus.bitrock.formation.formation_law` (4.8-4.20) while the bit cuts,
    with the formation's rows, the bit's constants c and the profile table as it takes
    them; zero cutting force and wear-flat bound in bit bounce (:func:`contact_rules`).
    """
    W_c, T_c, W_f_max, f_ratio, k, Z_b = formation_law(U_b, d, rows, c, tab)
    W_c, T_c, W_f_max = contact_rules(d, 0.0, False, W_c, T_c, W_f_max)
    return W_c, T_c, W_f_max, f_ratio, k, Z_b


@njit(cache=True, inline="always")
def delay_law(U_b, d, lag, no_cut, rows, c, tab):
    """:func:`interface_law` under the delay model (2.7-2.8): with ``no_cut`` the blades cut
    nothing while the bit is behind its cut front (W_c = T_c = 0, the wear-flat law kept).
    Inlined into its callers (see :func:`~drillcosim.fmus.bitrock.formation.formation_law`)."""
    W_c, T_c, W_f_max, f_ratio, k, Z_b = formation_law(U_b, d, rows, c, tab)
    W_c, T_c, W_f_max = contact_rules(d, lag, no_cut, W_c, T_c, W_f_max)
    return W_c, T_c, W_f_max, f_ratio, k, Z_b


BR_OK, BR_BAD_KINEMATICS, BR_HISTORY_SHORT, BR_BACKWARD, BR_TOO_FAST = 0, 1, 2, 3, 4
"""Status codes of :func:`bitrock_steps`."""


@njit(cache=True)
def bit_report(W_c, T_c, W_f, T_f, a, d):
    """W_b, T_b (5.7) of the realized contact and the MSE E = 2 T_b / (a^2 d) (3.26).

    E is the specific energy of the current depth of cut; it is reported as 0 while the
    bit does not cut (d <= 0), where (3.26) has no value.
    """
    W_b, T_b = W_c + W_f, T_c + T_f
    return W_b, T_b, (2.0 * T_b / (a * a * d) if d > 0.0 else 0.0)


@njit(cache=True, inline="always")
def write_law(U_b, d, lag, no_cut, rows, c, tab, y):
    """y[0:4] = (W_c, T_c, W_f_max, f_ratio), y[8:10] = (k*, Z_b): :func:`delay_law` at U_b,
    d."""
    y[0], y[1], y[2], y[3], y[8], y[9] = delay_law(U_b, d, lag, no_cut, rows, c, tab)


@njit(cache=True)
def bitrock_steps(m, dt, t_base, k, transport, no_cut, inp, state, rows, c, tab, y):
    """m steps of the component (module doc, steps 1-2) with the bit kinematics
    inp = (V_b, Omega_b, U_b, Phi_b, W_f, T_f) held; step j starts at U_b + j dt V_b,
    Phi_b + j dt Omega_b (positions extrapolated with the held velocities).

    state = (upsilon, ring_t, ring_phi, ring_u, idx, delay_out): with ``transport`` the cut
    surface ``upsilon`` (5.44) advances; else the delay history (ring_*, idx, delay_out of
    :func:`drillcosim.fmus.bitrock.delay.delay_step`, sampled at the step's midpoint, time
    t_base + (k + j + 1/2) dt).  rows: the formation's (:meth:`Formation.arrays`, rows
    ROW_L .. ROW_MU); c: the bit's constants (:func:`~drillcosim.fmus.bitrock.laws.bit_array`,
    layout BIT_B .. BIT_BLADE_ANGLE); tab: the profile table (rows TAB_U .. TAB_THX).
    y = (W_c, T_c, W_f_max, f_ratio, d, W_b, T_b, MSE, k*, Z_b, bounce steps, t_n, lag):
    the law's outputs, bounce count, t_n and lag after every step; W_b, T_b, MSE with the
    realized W_f, T_f (:func:`bit_report`) once all m steps are done.

    Returns (steps done, status): BR_OK; BR_BAD_KINEMATICS (step done + 1 refused: V_b,
    Omega_b not finite or dt <= 0, or the delay's sample not after the last one),
    BR_HISTORY_SHORT (the delay history too short), BR_BACKWARD (step ``done`` ended
    behind the cut front with no_cut off: the caller refuses the step).
    """
    V_b, Omega_b, U_0, Phi_0 = inp[0], inp[1], inp[2], inp[3]
    upsilon, ring_t, ring_phi, ring_u, idx, delay_out = state
    a, n, blade_angle = c[BIT_A], c[BIT_N], c[BIT_BLADE_ANGLE]
    lag = y[12]
    d = y[4]
    for j in range(m):
        U_b = U_0 + j * dt * V_b
        Phi_b = Phi_0 + j * dt * Omega_b
        if transport:
            sub = transport_step(upsilon, V_b, Omega_b, dt, n)
            if sub < 0:
                return j, (BR_TOO_FAST if sub == -2 else BR_BAD_KINEMATICS)
            d_n = depth_of_cut_per_blade(upsilon)
        else:
            U_b = U_b + 0.5 * dt * V_b
            status = delay_step(t_base + (k + j + 0.5) * dt, Phi_b + 0.5 * dt * Omega_b, U_b,
                                blade_angle, ring_t, ring_phi, ring_u, idx, delay_out)
            if status == 1:
                return j, BR_HISTORY_SHORT
            if status == 2:
                return j, BR_BAD_KINEMATICS
            y[11] = delay_out[0]
            d_n = delay_out[1]
            lag = delay_out[2]
            y[12] = lag
        d = n * d_n
        y[4] = d
        y[10] += in_bounce(d)
        write_law(U_b, d, lag, no_cut, rows, c, tab, y)
        if not no_cut and behind_cut_front(lag):
            return j + 1, BR_BACKWARD
    y[5], y[6], y[7] = bit_report(y[0], y[1], inp[4], inp[5], a, d)
    return m, BR_OK


class BitRockStepper:
    """Depth-of-cut model + interface law of one bit in one formation (module doc).

    Initialised at steady drilling with depth of cut per blade d_n0 = 2 pi V_0 / (n Omega_0)
    (C.5), the bit at depth U_0 (delay model: the steady history ends at U_b = U_0,
    Phi_b = 0 at t0).  ``advance(dt, u, m)`` takes m steps (:func:`bitrock_steps`); the
    outputs are the vector ``y`` (its layout there; also properties).  Time is t0 + k dt
    from an integer counter.  ``backward``: one of BACKWARD_MODES (delay model only; with
    "stop" :meth:`advance` ends at the first step behind the cut front, BR_BACKWARD).
    """

    component = "bitrock"

    def __init__(self, params: BitRockParams, V_0: float, Omega_0: float, t0: float = 0.0,
                 U_0: float = 0.0, backward: str = "stop"):
        check_choice("BitRockStepper.backward", backward, BACKWARD_MODES)
        self.params = params
        self.no_cut = backward == "no_cut"
        bit = params.bit
        profile = profile_for(bit)
        self.consts = bit_constants(bit, profile)
        self.table = profile.table()
        self.formation = Formation.from_params(params).arrays()
        self.b = bit.b
        c = self.consts
        self.c = bit_array(bit, profile)   # what the compiled laws take (layout BIT_B ..)
        d_n0 = 2.0 * math.pi * V_0 / (bit.n * Omega_0)
        self.transport = params.doc_model == "transport"
        if self.transport:
            self.cut = CutSurface(params.n_theta, bit.n, d_n0)
            self.delay = None
            self._history = (np.empty(1),) * 3 + (np.zeros(3, dtype=np.int64), np.zeros(3))
        else:
            self.cut = None
            self.delay = DelayHistory(bit.n, Omega_0, V_0, t_0=t0, u_0=U_0)
            h = self.delay
            self._history = (h.ring_t, h.ring_phi, h.ring_u, h.idx, h.out)
        self._upsilon = self.cut.upsilon if self.transport else np.empty(1)
        self.t0 = float(t0)
        self.k = 0
        self.dt = 0.0
        self.y = np.zeros(13)
        self._inputs = np.zeros(6)
        self.y[4] = c.n * d_n0
        self.y[11] = 2.0 * math.pi / (bit.n * Omega_0)
        write_law(U_0, self.d, 0.0, self.no_cut, self.formation, self.c, self.table, self.y)
        self.y[5], self.y[6], self.y[7] = self.report(0.0, 0.0)
        # the array arguments of bitrock_steps after u, bound once
        self._arrays = ((self._upsilon, *self._history), self.formation, self.c, self.table,
                        self.y)

    @property
    def t(self) -> float:
        return self.t0 + self.k * self.dt

    def state_fields(self) -> StateFields:
        """What a saved state holds besides ``y`` (whose d, bounce count and lag the next
        step reads): the time counter and the cut surface or the delay history (the
        other model's arrays are placeholders; ``_inputs`` is work space of :meth:`step`)."""
        return StateFields(arrays={"upsilon": self.cut.upsilon} if self.transport else {},
                           attributes={"t0": (self, "t0"), "k": (self, "k"), "dt": (self, "dt")},
                           parts={} if self.transport else {"delay": self.delay},
                           facts={"doc_model": self.params.doc_model})

    W_c = property(lambda self: self.y.item(0), doc="cutting force (5.11a / 4.10) [N]")
    T_c = property(lambda self: self.y.item(1), doc="cutting torque (5.11b / 4.9) [N m]")
    W_f_max = property(lambda self: self.y.item(2), doc="wear-flat force bound (5.8a) [N]")
    f_ratio = property(lambda self: self.y.item(3), doc="friction ratio bound (5.8b) [m]")
    d = property(lambda self: self.y.item(4), doc="total depth of cut n d_n (5.16) [m]")
    layer = property(lambda self: int(self.y.item(8)), doc="layer index k* (4.8)")
    Z_b = property(lambda self: self.y.item(9), doc="engagement in layer k* (4.8) [m]")
    n_bounce_steps = property(lambda self: int(self.y.item(10)),
                              doc="steps ended in bit bounce (:func:`in_bounce`)")
    t_n = property(lambda self: self.y.item(11), doc="delay t_n (2.8; delay model) [s]")
    lag = property(lambda self: self.y.item(12),
                   doc="angle behind the cut front (delay model) [rad]")

    def step(self, dt: float, V_b: float, Omega_b: float, U_b: float, Phi_b: float = 0.0) -> int:
        """One step of :meth:`advance` with the bit at U_b, Phi_b and no realized wear-flat
        contact (W_b, T_b are then the cutting law's); returns the status."""
        self._inputs[:4] = V_b, Omega_b, U_b, Phi_b
        return self.advance(dt, self._inputs, 1)[1]

    def advance(self, dt: float, u: np.ndarray, m: int) -> tuple[int, int]:
        """m steps of :func:`bitrock_steps` with u = (V_b, Omega_b, U_b, Phi_b, W_f, T_f)
        held; returns its (steps done, status), status BR_OK or BR_BACKWARD.
        Raises :class:`~drillcosim.fmus.bitrock.delay.DelayHistoryTooShort`,
        :class:`~drillcosim.fmus.bitrock.transport.SubstepBoundError` (a bit too fast for
        MAX_SUBSTEPS) or ValueError (bad kinematics) naming the time."""
        if dt != self.dt:
            self.t0, self.k, self.dt = self.t, 0, dt
        done, status = bitrock_steps(m, dt, self.t0, self.k, self.transport, self.no_cut, u,
                                     *self._arrays)
        self.k += done
        if status == BR_HISTORY_SHORT:
            raise self.delay.too_short(self.t0 + (self.k + 0.5) * dt)
        if status == BR_TOO_FAST:
            raise SubstepBoundError(too_fast_message(f"bit-rock at t = {self.t!r} s", float(u[1]),
                                                     self.consts.n, dt,
                                                     self.cut.upsilon.shape[0] - 1))
        if status == BR_BAD_KINEMATICS:
            V_b, Omega_b, U_b, Phi_b = u[:4].tolist()
            raise ValueError(f"bit-rock at t = {self.t!r} s: cannot step with V_b = {V_b!r} m/s, "
                             f"Omega_b = {Omega_b!r} rad/s, U_b = {U_b!r} m, Phi_b = {Phi_b!r} "
                             f"rad, dt = {dt!r} s (need finite values and dt > 0)")
        return done, status

    def report(self, W_f: float, T_f: float):
        """W_b, T_b, MSE of the realized contact W_f, T_f (:func:`bit_report`)."""
        return bit_report(self.W_c, self.T_c, W_f, T_f, self.consts.a, self.d)

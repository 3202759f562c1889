"""Cut-surface transport PDE of the depth of cut, eqs. (5.13)-(5.16), upwind scheme (5.44).

The depth of uncut rock ahead of a blade, Upsilon(t, theta), theta in [0, 1] the angle
behind a blade normalised by the blade spacing 2 pi / n, obeys

    dUpsilon/dt + Omega_b n/(2 pi) dUpsilon/dtheta = V_b,   Upsilon(t, 0) = 0,    (5.13-14)

and each blade cuts d_n = Upsilon(t, 1), the bit d = n d_n (5.15-16).  Rock surface
points are fixed in the ground: in the bit frame they travel from theta = 0 (just cut)
to theta = 1 (met by the next blade) while the bit descends by V_b.

Grid and scheme.  Nodes theta_p = p / N, p = 0..N (N = ``n_theta``, array length N + 1),
first-order upwind (5.44) with the Courant number of the cut surface

    C = Omega_b n dt / (2 pi dtheta) = Omega_b n dt N / (2 pi).

Upwind is exact at C = 1 (a shift by one cell per step) and the steady profile
Upsilon = d_n0 theta, d_n0 = 2 pi V_0 / (n Omega_0) (C.5), is an exact fixed point for
every C (the update of a linear profile is exact), so the scheme only diffuses the
departures from steady cutting.  Its modified equation adds the diffusion
(Omega_b n / (4 pi N)) (1 - C) d2Upsilon/dtheta2: a feature crossing the blade spacing
once is smeared over a width sigma = sqrt((1 - C) / N) in theta.

Default grid.  At the nominal 60 rpm (Omega_0 = 2 pi rad/s), n = 6 and the drill-pipe
step dt = 1 ms, C = 1 needs N = 2 pi / (n Omega_0 dt) = 166.67 cells, not an integer.
N = 167 gives C = 1.002 > 1 and would force two sub-steps of C = 0.501 (the most
diffusive choice); N = 166 gives C = 0.996, one step, sigma = 0.005 (0.5 % of the blade
spacing).  :func:`n_theta_courant_one` returns this largest N with C <= 1 for any
operating point (60 rpm: 166; 30 rpm: 333; 120 rpm: 83).  With N = 100, C = 0.6 and
sigma = 0.063.

Fast rotation.  In stick-slip Omega_b reaches several times Omega_0: the kernel then
takes m = ceil(C) equal sub-steps of dt / m (C / m <= 1, landing exactly on dt) and
returns m.

Regimes the thesis leaves open, chosen here:

(a) torsional stick, Omega_b = 0: no transport; Upsilon grows by V_b dt at every node
    and d_n grows by V_b dt: the bit presses into (V_b > 0) or lifts from (V_b < 0) the
    rock without turning.  Behind the blade (theta = 0) the wear-flat crushes the rock
    down to the tip while it presses (Upsilon(0) = 0, (5.14)) and leaves it where it was
    when it lifts (Upsilon(0) < 0): rock does not grow back under a lifted blade, which
    (5.14) kept at the tip would make it do.
(b) backward rotation, Omega_b < 0 (excluded by the thesis after (5.44)): the rock
    surface still moves with the ground, now from theta = 1 towards theta = 0, so the
    scheme upwinds from the theta = 1 side.  The mirror of (5.14) is the inflow value:
    a blade turning backwards leaves the rock at its tip level on the side it leaves
    behind, Upsilon(t, 1) = 0, so d_n = 0 (the forward-facing cutting face cuts nothing)
    while theta = 0 is an outflow boundary.  The surface the blade swept backwards is
    transported back when forward rotation resumes, and (5.14) is imposed again.
(c) bit bounce, Upsilon(t, 1) < 0: the blade is above the rock and cuts nothing, so the
    surface behind it is the one it met, not its tip level: the boundary condition
    becomes Upsilon(t, 0) = min(0, Upsilon(t, 1)) (with n identical blades the rock met
    at theta = 1 is the rock left at theta = 0).  While the blade cuts (Upsilon(1) >= 0)
    this is (5.14).  Keeping (5.14) in bounce would lay new rock at the tip of a blade
    in the air, which the bit could then climb on.

Boundary node and the blade's cut.  Nodes 0 and N are the two sides of the blade at one
place in the rock: N the rock it meets (uncut), 0 the rock it leaves.  In a step at
Courant number C the cell of node 0 holds the part 1 - C of the rock that was behind the
blade, moved by V_b dt, and the part C that passed under it, Upsilon_N; the blade cuts
each down to its tip:

    Upsilon_0 <- (1 - C) min(0, Upsilon_0 + V_b dt) + C min(0, Upsilon_N).

At C = 1 this is regime (c) (and (5.14) while the blade cuts), at C = 0 regime (a); in
steady cutting it is (5.14).  With (a) and (c) the transported surface is, at C = 1 and
C = 0, the rock surface in the ground frame that each blade pass leaves (a blade cuts
the rock above its tip, nothing else: ``tests/bitrock/test_transport.py``,
``test_flight_lands_on_the_surface_it_left``), so a bit in flight lands on the surface
it left, after any number of blade periods and torsional sticks.  The cutting law gives zero force
    for d_n < 0 (:mod:`drillcosim.fmus.bitrock.stepper`); :class:`CutSurface` counts these steps.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from ..common.validation import check_range


@numba.njit(cache=True)
def steady_depth_of_cut(v_0, omega_0, n):
    """Nominal depth of cut per blade d_n0 = 2 pi V_0 / (n Omega_0), eq. (C.5)."""
    return 2.0 * math.pi * v_0 / (n * omega_0)


@numba.njit(cache=True)
def steady_profile(upsilon, d_n0):
    """Steady cut surface Upsilon_p = d_n0 theta_p, theta_p = p / N (5.13 with C.5), in place."""
    n_theta = upsilon.shape[0] - 1
    for p in range(n_theta + 1):
        upsilon[p] = d_n0 * p / n_theta


@numba.njit(cache=True)
def depth_of_cut_per_blade(upsilon):
    """Depth of cut of one blade d_n = Upsilon(t, theta = 1), eq. (5.15); total d = n d_n (5.16)."""
    return upsilon[upsilon.shape[0] - 1]


@numba.njit(cache=True)
def courant_number(omega_b, n, dt, n_theta):
    """Courant number of the cut surface C = Omega_b n dt / (2 pi dtheta), dtheta = 1/N (5.44)."""
    return omega_b * n * dt * n_theta / (2.0 * math.pi)


@numba.njit(cache=True)
def n_substeps(courant):
    """Number m >= 1 of equal sub-steps that keeps |C| / m <= 1 (upwind stability of 5.44).

    A relative 1e-12 of slack keeps a Courant number that is 1 up to round-off at one
    exact (non-diffusive) step instead of two half steps of C = 0.5.
    """
    return max(1, int(math.ceil(abs(courant) * (1.0 - 1e-12))))


MAX_SUBSTEPS = 1000
"""Most sub-steps of one cut-surface step (chosen: a bit turning 1000 times faster than the
Courant-1 grid allows, ~60,000 rpm at the default grid, has left the physics; a diverging
BHA reached 3e9 rad/s and made one step take hours)."""


class SubstepBoundError(RuntimeError):
    """A cut-surface step would need more than MAX_SUBSTEPS sub-steps."""


@numba.njit(cache=True, inline="always")
def below_tip(x):
    """min(0, x): the rock left by a blade that cuts everything above its tip.  Written as
    a select, which gives min(0.0, x)'s value for every x (0.0 for x = -0.0 and for NaN)
    at a fraction of the cost of numba's generic min: with two of them the cut-surface
    step took ~20% longer than with the select (bench/bench_ch5_pieces.py)."""
    return x if x < 0.0 else 0.0


@numba.njit(cache=True)
def transport_step(upsilon, v_b, omega_b, dt, n):
    """Advance the cut surface by dt with the upwind scheme (5.44), in place.

    Omega_b >= 0: Upsilon_p <- Upsilon_p - C (Upsilon_p - Upsilon_{p-1}) + V_b dt, p = 1..N,
    then Upsilon_0 <- (1 - C) min(0, Upsilon_0 + V_b dt) + C min(0, Upsilon_N) (the cut
    behind the blade, regimes (a) and (c) of the module doc; (5.14) while the blade cuts
    and moves down).  Omega_b < 0: upwind from theta = 1,
    Upsilon_p <- Upsilon_p + |C| (Upsilon_{p+1} - Upsilon_p) + V_b dt, p = 0..N-1, then
    Upsilon_N = 0 (regime (b) of the module docstring).  The boundary value is imposed
    after the update, so that in the first step after a reversal the boundary node still
    holds the rock on that side of the blade (the blade moves away from it; it is not
    cut).  In forward rotation alone this is (5.44) exactly.  V_b, Omega_b are held over
    dt, which is split into m = ceil(|C|) equal sub-steps.

    Returns m, or (state untouched) -1 if V_b, Omega_b are not finite or dt is not > 0,
    -2 if m would exceed MAX_SUBSTEPS.
    """
    n_theta = upsilon.shape[0] - 1
    if not (np.isfinite(v_b) and np.isfinite(omega_b) and dt > 0.0):
        return -1
    courant = courant_number(omega_b, n, dt, n_theta)
    if abs(courant) > MAX_SUBSTEPS:
        return -2
    m = n_substeps(courant)
    dt_sub = dt / m
    c = abs(courant_number(omega_b, n, dt_sub, n_theta))
    rise = v_b * dt_sub
    for _ in range(m):
        if omega_b >= 0.0:
            behind = upsilon[0]
            prev = behind         # ascending sweep carrying the old neighbour (vectorises)
            for p in range(1, n_theta + 1):
                cur = upsilon[p]
                upsilon[p] = cur + (rise - c * (cur - prev))
                prev = cur
            upsilon[0] = ((1.0 - c) * below_tip(behind + rise)
                          + c * below_tip(upsilon[n_theta]))
        else:
            for p in range(n_theta):
                upsilon[p] += rise + c * (upsilon[p + 1] - upsilon[p])
            upsilon[n_theta] = 0.0
    return m


def too_fast_message(where: str, omega_b: float, n: int, dt: float, n_theta: int) -> str:
    """Why a step was refused by the MAX_SUBSTEPS bound."""
    courant = float(courant_number(omega_b, n, dt, n_theta))
    return (f"{where}: Omega_b = {omega_b!r} rad/s gives the cut-surface Courant number "
            f"{courant:.4g} over dt = {dt!r} s, more than MAX_SUBSTEPS = {MAX_SUBSTEPS} "
            f"sub-steps (the bit speed diverged)")


def n_theta_courant_one(omega_0: float, n: int, dt: float) -> int:
    """Largest cell count N with Courant number C <= 1 at (Omega_0, n, dt) (5.44).

    N = floor(2 pi / (n Omega_0 dt)), with the same round-off slack as :func:`n_substeps`,
    so that steady drilling takes one step of C closest to 1 (least numerical diffusion).
    """
    check_range("omega_0", omega_0, 0.0, lo_open=True)
    check_range("n", n, 1)
    check_range("dt", dt, 0.0, lo_open=True)
    n_theta = int(2.0 * math.pi / (n * omega_0 * dt))
    while n_substeps(courant_number(omega_0, n, dt, n_theta + 1)) == 1:
        n_theta += 1
    while n_theta > 1 and n_substeps(courant_number(omega_0, n, dt, n_theta)) > 1:
        n_theta -= 1
    return n_theta


class CutSurface:
    """The cut surface Upsilon on N + 1 nodes, stepped by :func:`transport_step`.

    Starts from the steady profile d_n0 theta (C.5).  Counts the steps that end in
    backward rotation or bit bounce (d_n < 0), and the largest sub-step count taken.
    """

    def __init__(self, n_theta: int, n: int, d_n0: float):
        check_range("CutSurface.n_theta", n_theta, 2)
        check_range("CutSurface.n", n, 1)
        check_range("CutSurface.d_n0", d_n0, 0.0)
        self.n = int(n)
        self.upsilon = np.empty(int(n_theta) + 1)
        steady_profile(self.upsilon, d_n0)
        self.n_backward_steps = 0
        self.n_lift_off_steps = 0
        self.max_substeps = 0

    @property
    def d_n(self) -> float:
        """Depth of cut per blade, eq. (5.15); negative during bit bounce."""
        return float(depth_of_cut_per_blade(self.upsilon))

    def step(self, v_b: float, omega_b: float, dt: float) -> int:
        """Advance by dt with the bit velocities held; returns the number of sub-steps."""
        m = transport_step(self.upsilon, v_b, omega_b, dt, self.n)
        if m == -2:
            raise SubstepBoundError(too_fast_message("bit-rock cut surface", omega_b, self.n,
                                                     dt, self.upsilon.shape[0] - 1))
        if m < 0:
            raise ValueError(f"bit-rock cut surface: cannot step with V_b = {v_b!r} m/s, "
                             f"Omega_b = {omega_b!r} rad/s, dt = {dt!r} s (need finite "
                             f"velocities and dt > 0)")
        self.max_substeps = max(self.max_substeps, m)
        self.n_backward_steps += omega_b < 0.0
        self.n_lift_off_steps += self.d_n < 0.0
        return m

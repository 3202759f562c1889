"""Spatial grid of the drill-pipe wave PDEs, one per wave family, and its Courant numbers.

Both families (axial a, torsional t) are stepped with one time step dt, the step of
Algorithm 5.1, on uniform grids x_p = p dx_i, p = 0..N_i, dx_i = L / N_i, spanning the
whole pipe.  The upwind scheme (5.35) is stable for Courant numbers
C_i = c_i dt / dx_i in (0, 1] and is exact transport at C_i = 1.

Both families cannot run at C = 1 with one dt on grids of the same length L: that
needs L / (c_a dt) and L / (c_t dt) both integer, i.e. c_a / c_t = sqrt(E / G) rational,
which steel does not give (sqrt(200 / 77) is irrational).  Shortening one family's grid
to a multiple of c dt would change the pipe length that family sees, and giving each
family its own dt would break the one-step exchange with the BHA.  So the default
takes, per family, the most cells (the finest grid) that satisfy the CFL condition,

    N_i = floor(L / (c_i dt)),      C_i = c_i dt N_i / L <= 1,

which is exactly C_i = 1 whenever L / (c_i dt) is an integer, and otherwise the Courant
number closest to 1 from below.  With Table B.3 steel and the default dt = 1e-3 s the
axial family is exact for L in {700, 1000, 1500} m (c_a dt = 5 m; N_a = 140, 200, 300)
and the torsional family runs at C_t = 0.99898 for L = 1000 m (N_t = 322; 0.99721 for
700 m), whose numerical diffusion c_t dx_t (1 - C_t) / 2 = 4.9 m2/s smears a torsional
front by about sqrt(2 * 4.9 * 10) = 10 m over 10 s of simulation.  A dt with
dt = L / (c_t N_t) makes the torsional family exact instead.  Explicit N_a, N_t (coarser
grids, C < 1) are accepted; a grid with C > 1 is rejected, so a refinement study refines
dt with dx.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.validation import ParameterError, check_range
from .params import DrillPipeParams

# Relative round-off allowed when deciding that L / (c dt) is an integer and that a
# Courant number is 1: dt, c and L are decimal inputs, so their binary quotient carries
# a few ulps of error (e.g. 1000 / (5000 * 1e-3)).  1e-12 is far above that and far
# below any physical meaning; a Courant number within it of 1 is set to exactly 1.
ROUND_OFF = 1e-12


@dataclass(frozen=True)
class PipeGrid:
    """Uniform grids of the axial (a) and torsional (t) families with one time step dt."""

    dt: float    # time step [s]
    N_a: int     # axial cells (nodes p = 0..N_a)
    N_t: int     # torsional cells
    dx_a: float  # axial cell size L / N_a [m]
    dx_t: float  # torsional cell size L / N_t [m]
    C_a: float   # axial Courant number c_a dt / dx_a
    C_t: float   # torsional Courant number c_t dt / dx_t

    @property
    def x_a(self) -> np.ndarray:
        """Axial nodes x_p = p dx_a [m]."""
        return self.dx_a * np.arange(self.N_a + 1)

    @property
    def x_t(self) -> np.ndarray:
        """Torsional nodes x_p = p dx_t [m]."""
        return self.dx_t * np.arange(self.N_t + 1)


def most_cells(L: float, c: float, dt: float) -> int:
    """Most cells N with c dt N / L <= 1 (up to ROUND_OFF): N = floor(L / (c dt)), at least 1.

    N = 1 with c dt > L still violates the CFL condition; :func:`courant` rejects it.
    """
    n = L / (c * dt)
    n_int = round(n)
    if n_int >= 1 and abs(n - n_int) <= ROUND_OFF * n:
        return int(n_int)
    return max(1, math.floor(n))


def courant(L: float, c: float, dt: float, N: int, family: str) -> float:
    """Courant number c dt N / L of one family; ParameterError unless it is in (0, 1].

    A value within ROUND_OFF of 1 is returned as exactly 1.0 (exact transport).
    """
    C = c * dt * N / L
    if abs(C - 1.0) <= ROUND_OFF:
        return 1.0
    check_range(f"{family} Courant number C = c dt / dx (c = {c:.6g} m/s, dt = {dt:g} s, "
                f"dx = {L / N:.6g} m, N = {N})", C, 0.0, 1.0, lo_open=True)
    return C


MAX_CELLS = 10**6
"""Most cells per family (chosen: 8 MB per invariant and ~1 ms per step, 5000 times the
thesis's grid of N_a = 200; a finer grid is a parameter mistake, e.g. dt in us over km)."""


def _cells(name: str, N, default: int) -> int:
    if N is None:
        N = default
    elif isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 1:
        raise ParameterError(f"PipeGrid.{name} = {N!r} is not allowed; it must be an integer >= 1")
    if N > MAX_CELLS:
        raise ParameterError(f"PipeGrid.{name} = {N} cells (L / (c dt)) is outside the allowed "
                             f"range [1, {MAX_CELLS}]: a longer pipe or a smaller dt than the "
                             f"grid can hold (MAX_CELLS)")
    return int(N)


def pipe_grid(p: DrillPipeParams, N_a: int | None = None, N_t: int | None = None) -> PipeGrid:
    """Grids of both families for the pipe p with the PDE time step p.dt.

    N_a, N_t default to :func:`most_cells` (Courant number 1 when L / (c dt) is an
    integer, else the largest Courant number below 1); raises ParameterError naming the
    family if a given N makes its Courant number exceed 1.
    """
    N_a = _cells("N_a", N_a, most_cells(p.L, p.c_a, p.dt))
    N_t = _cells("N_t", N_t, most_cells(p.L, p.c_t, p.dt))
    return PipeGrid(dt=p.dt, N_a=N_a, N_t=N_t, dx_a=p.L / N_a, dx_t=p.L / N_t,
                    C_a=courant(p.L, p.c_a, p.dt, N_a, "axial"),
                    C_t=courant(p.L, p.c_t, p.dt, N_t, "torsional"))

r"""Drill-pipe wave PDEs in Riemann invariants: first-order upwind kernels (Sec. 5.3.1-5.3.2).

Each wave family i in {a (axial), t (torsional)} has a velocity v (V or Omega), a force f
(W or T, positive in compression / in the top-drive sense), wave speed c_i, damping k_i
and characteristic impedance Z_a = A E / c_a, Z_t = J G / c_t.  Its Riemann invariants

    alpha = v + f / Z   (downward, speed +c),   beta = v - f / Z   (upward, speed -c)
                                                                       (5.26), (5.27)
obey alpha_t + c alpha_x = -S, beta_t - c beta_x = -S with S = k/2 (alpha + beta) = k v
(5.28)-(5.31).  On nodes x_p = p dx, p = 0..N, the upwind scheme (5.35) with the source
taken at the updated node and the old time level reads, with C = c dt / dx,

    alpha_p^{n+1} = (1 - C) alpha_p^n + C alpha_{p-1}^n - dt S_p^n,   p = 1..N
    beta_p^{n+1}  = (1 - C) beta_p^n  + C beta_{p+1}^n  - dt S_p^n,   p = 0..N-1

(the convex form of (5.35): at C = 1 and k = 0 it copies values bit for bit).  The
boundary nodes alpha_0 and beta_N come from the boundary conditions (5.32), (5.33).

Time levels.  The state at level n is alpha, beta on all nodes, boundary nodes included,
satisfying the boundary conditions with the inputs at t^n.  :func:`pipe_step` advances it
to t^{n+1} with the inputs at t^{n+1} (the BHA's end-of-step velocities V_L^E, Omega_L^E
of (5.42) / (5.45) and the rig's H_0, Omega_0): upwind (step 9 of Algorithm 5.1), top
condition (step 1) and bottom condition (step 8) on the new level, then the interface
force and torque (step 2).  Algorithm 5.1 lists step 8 before step 9, which pairs the
end-of-step velocity V_L^{n+1} with the start-of-step alpha_N^n; pairing it with
alpha_N^{n+1} instead keeps every level a consistent discrete state (the outputs are the
state at t^{n+1}, W_L = Z_a (alpha_{a,N}^{n+1} - V_L)) and transports a prescribed end
motion exactly at C = 1 rather than one step early.  In a loop "BHA step, pipe step" the
sequence of operations is otherwise that of Algorithm 5.1.

Discrete steady state.  With v = v_0 uniform, S_p = k v_0 at every node and the upwind
difference of a linear profile is exact, so the continuous steady state of (5.2b)/(5.4b),
f(x) = f(0) - k rho A v_0 x (k rho J for torsion), sampled at the nodes, is an exact fixed
point of the scheme for every Courant number: there is no O(k dx) correction
(:func:`steady_state`; a steady run stays there to round-off).

Deviated well.  On a surveyed path :func:`deviated_pipe_step` adds, after the transport
and the end conditions, the weight and wall-friction source of :mod:`.deviation` as a
velocity-only splitting step; :func:`pipe_step` stays the vertical pipe of (5.2b).

Energy.  The stored energy density rho A V^2/2 + W^2/(2 A E) equals Z (alpha^2 + beta^2)
/ (4 c) (same for torsion); summed with the trapezoidal rule it is conserved exactly by the
scheme at C = 1 with k = 0 and energy-free ends (v = 0 or f = 0), since each step then
only permutes the 2N independent invariants (alpha_1..N, beta_0..N-1) up to sign.
"""
from __future__ import annotations

import math

import numba

from .deviation import well_source


# --- conversions (5.26), (5.27), (5.43) ---------------------------------------------

@numba.njit(cache=True)
def velocity(alpha, beta):
    """Velocity v = (alpha + beta) / 2 from the invariants, inverse of (5.26) / (5.27)."""
    return 0.5 * (alpha + beta)


@numba.njit(cache=True)
def force(alpha, beta, Z):
    """Force f = Z (alpha - beta) / 2 from the invariants, eq. (5.43a) / (5.43b)."""
    return 0.5 * Z * (alpha - beta)


@numba.njit(cache=True)
def to_invariants(v, f, Z, alpha, beta):
    """alpha = v + f / Z, beta = v - f / Z on arrays, in place, eq. (5.26) / (5.27)."""
    for p in range(v.shape[0]):
        alpha[p] = v[p] + f[p] / Z
        beta[p] = v[p] - f[p] / Z


@numba.njit(cache=True)
def from_invariants(alpha, beta, Z, v, f):
    """v, f from alpha, beta on arrays, in place, inverse of (5.26) / (5.27)."""
    for p in range(alpha.shape[0]):
        v[p] = velocity(alpha[p], beta[p])
        f[p] = force(alpha[p], beta[p], Z)


# --- boundary conditions (5.32), (5.33) ---------------------------------------------

@numba.njit(cache=True)
def alpha_top_hookload(beta_0, H_0, Z_a):
    """Downward axial invariant at x = 0 from W(t, 0) = -H_0, eq. (5.32a) / (5.5a)."""
    return beta_0 - 2.0 * H_0 / Z_a


@numba.njit(cache=True)
def velocity_end(incoming, v):
    """Outgoing invariant at a velocity-imposed end, 2 v - incoming, eq. (5.32b) / (5.33).

    Top: alpha_t(0) = 2 Omega_0 - beta_t(0) (5.32b); bottom: beta_a(L) = 2 V_L - alpha_a(L)
    (5.33a), beta_t(L) = 2 Omega_L - alpha_t(L) (5.33b).
    """
    return 2.0 * v - incoming


# --- upwind scheme (5.35) with source (5.29) / (5.31) ---------------------------------

@numba.njit(cache=True)
def upwind_family(alpha, beta, C, dt, k):
    """One upwind step of one family in place: (5.35a/b) for (5.28) / (5.30).

    alpha on p = 1..N, beta on p = 0..N-1; boundary nodes alpha_0, beta_N are left for
    the boundary conditions.  The damping source S = k/2 (alpha + beta) (5.29) / (5.31)
    of the old level is taken where the characteristic departs (the upwind mix of the
    nodes), i.e. the source is applied to every node and the result transported:

        g_p = alpha_p - h (alpha_p + beta_p),  b_p = beta_p - h (alpha_p + beta_p),
        h = k dt / 2,
        alpha_p <- (1 - C) g_p + C g_{p-1},   beta_p <- (1 - C) b_p + C b_{p+1}.

    (5.35) as printed takes S_p^n at the arrival node p; at C = 1 that couples alpha
    arriving from p-1 with beta leaving p, and the grid-scale mode (alternating signs,
    theta = pi) then grows by 1 + k dt per step, e^{k t} (von Neumann: eigenvalue
    -(1 + 2h)).  Here each step is the source map [[1-h, -h], [-h, 1-h]] (eigenvalues 1
    and 1 - k dt, non-expansive for k dt <= 2) followed by convex transport, so the sum
    of alpha^2 + beta^2 (the stored energy) never grows.  Same first order, same fixed
    point (the steady linear profile, module doc), and identical to the printed scheme
    for k = 0.  One ascending sweep; the departure values of node p-1 are carried.
    """
    N = alpha.shape[0] - 1
    h = 0.5 * k * dt
    s = h * (alpha[0] + beta[0])
    g_prev = alpha[0] - s
    b_here = beta[0] - s
    s = h * (alpha[1] + beta[1])
    b_next = beta[1] - s
    beta[0] = (1.0 - C) * b_here + C * b_next
    g_here = alpha[1] - s
    b_here = b_next
    for p in range(1, N):
        s = h * (alpha[p + 1] + beta[p + 1])
        g_next = alpha[p + 1] - s
        b_next = beta[p + 1] - s
        alpha[p] = (1.0 - C) * g_here + C * g_prev
        beta[p] = (1.0 - C) * b_here + C * b_next
        g_prev = g_here
        g_here = g_next
        b_here = b_next
    alpha[N] = (1.0 - C) * g_here + C * g_prev


# --- the pipe step of Algorithm 5.1 ----------------------------------------------------

CONSTANTS = ("C_a", "C_t", "dt", "k_a", "k_t", "Z_a", "Z_t", "mu_m", "m_ratio", "r_po",
             "g_1", "g_2", "g_3")
"""The pipe's scalar constants, in the order of the array c of :func:`pipe_steps`: the
grid's Courant numbers and step, damping, impedances, and for the wall friction of a
deviated well mu_s / (rho A) [m/kg], the mass ratio
m_t / m_a = J / (A r_po^2), r_po [m] and the disc step's Newton thresholds of that mass
ratio (:func:`.deviation.newton_thresholds`, computed once)."""
C_A, C_T, DT, K_A, K_T, Z_A, Z_T, MU_M, M_RATIO, R_PO, G_1, G_2, G_3 = range(13)
"""Indices of :data:`CONSTANTS` in c."""
N_CONSTANTS = len(CONSTANTS)


@numba.njit(cache=True)
def boundary_outputs(alpha_a, beta_a, alpha_t, beta_t, Z_a, Z_t):
    """(W_L, T_L, T_0, V_0) of the current level: interface force and torque (5.43a/b),
    surface torque T_0 = T(t, 0) and hook speed V_0 = V(t, 0) (5.26), (5.27)."""
    N_a = alpha_a.shape[0] - 1
    N_t = alpha_t.shape[0] - 1
    W_L = force(alpha_a[N_a], beta_a[N_a], Z_a)
    T_L = force(alpha_t[N_t], beta_t[N_t], Z_t)
    T_0 = force(alpha_t[0], beta_t[0], Z_t)
    V_0 = velocity(alpha_a[0], beta_a[0])
    return W_L, T_L, T_0, V_0


@numba.njit(cache=True, inline="always")
def pipe_step(alpha_a, beta_a, alpha_t, beta_t, V_L, Omega_L, H_0, Omega_0, c):
    """Advance the pipe from t^n to t^{n+1}: steps 9, 1, 8, 2 of Algorithm 5.1.

    Upwind (5.35) of the four families, then on the new level the top conditions (5.32a/b)
    with H_0, Omega_0 and the bottom conditions (5.33a/b) with the interface velocities
    V_L, Omega_L (all four inputs at t^{n+1}), then W_L, T_L by (5.43a/b); c holds the
    constants of :data:`CONSTANTS`.  Arrays are updated in place; returns (W_L, T_L, T_0,
    V_0) at t^{n+1}.

    Inlined into its callers (``inline="always"``) and calling the upwind sweeps directly:
    every numba call with array arguments reference-counts each array, and so does every
    inlined layer of calls; one layer more between the loop and the sweeps (a separate
    transport-and-ends function) cost the chapter-5 loop ~9% (variants of the loop timed
    back to back in one process; bench/bench_ch5_pieces.py times the pipe step alone).
    """
    C_a, C_t, dt, k_a, k_t, Z_a, Z_t = c[C_A], c[C_T], c[DT], c[K_A], c[K_T], c[Z_A], c[Z_T]
    upwind_family(alpha_a, beta_a, C_a, dt, k_a)
    upwind_family(alpha_t, beta_t, C_t, dt, k_t)
    N_a = alpha_a.shape[0] - 1
    N_t = alpha_t.shape[0] - 1
    alpha_a[0] = alpha_top_hookload(beta_a[0], H_0, Z_a)
    alpha_t[0] = velocity_end(beta_t[0], Omega_0)
    beta_a[N_a] = velocity_end(alpha_a[N_a], V_L)
    beta_t[N_t] = velocity_end(alpha_t[N_t], Omega_L)
    return boundary_outputs(alpha_a, beta_a, alpha_t, beta_t, Z_a, Z_t)


@numba.njit(cache=True)
def deviated_pipe_step(alpha_a, beta_a, alpha_t, beta_t, V_L, Omega_L, H_0, Omega_0, c,
                       dev_a, dev_t):
    """:func:`pipe_step` of a pipe in a deviated well: the vertical step (transport and
    ends; its outputs are those of the level before the source), then the weight and
    wall-friction source (:func:`deviation.well_source`, a velocity-only splitting step
    that keeps the end conditions), then W_L, T_L (5.43a/b).  c holds the constants of
    :data:`CONSTANTS`; dev_a, dev_t the per-node records of
    :func:`deviation.deviation_records`."""
    pipe_step(alpha_a, beta_a, alpha_t, beta_t, V_L, Omega_L, H_0, Omega_0, c)
    well_source(alpha_a, beta_a, alpha_t, beta_t, c, dev_a, dev_t)
    return boundary_outputs(alpha_a, beta_a, alpha_t, beta_t, c[Z_A], c[Z_T])


@numba.njit(cache=True, inline="always")
def pipe_update(alpha_a, beta_a, alpha_t, beta_t, V_L, Omega_L, H_0, Omega_0, c, dev_a, dev_t):
    """One step of the pipe with the constants c (:data:`CONSTANTS`): :func:`pipe_step`, or
    :func:`deviated_pipe_step` if dev_a has rows (a deviated well).  What pipe_steps and
    the monolithic chapter-5 loop step; returns (W_L, T_L, T_0, V_0) at t^{n+1}.

    dev_a = dev_t = None is the vertical pipe too, decided when the caller compiles (numba
    drops the branch on a None argument): a loop that knows its pipe is vertical then
    carries neither the deviated step nor its arrays, which cost the chapter-5 loop ~5%
    (the loop with and without the branch timed back to back in one process)."""
    if dev_a is not None and dev_a.shape[0] > 0:
        return deviated_pipe_step(alpha_a, beta_a, alpha_t, beta_t, V_L, Omega_L, H_0,
                                  Omega_0, c, dev_a, dev_t)
    return pipe_step(alpha_a, beta_a, alpha_t, beta_t, V_L, Omega_L, H_0, Omega_0, c)


@numba.njit(cache=True)
def write_outputs(alpha_a, beta_a, alpha_t, beta_t, Z_a, Z_t, y):
    """y = (W_L, T_L, T_0, V_0, alpha_a(L), alpha_t(L)) of the current level: the outputs
    of :func:`boundary_outputs` and the incoming invariants at x = L (5.26a, 5.27a)."""
    y[0], y[1], y[2], y[3] = boundary_outputs(alpha_a, beta_a, alpha_t, beta_t, Z_a, Z_t)
    y[4] = alpha_a[alpha_a.shape[0] - 1]
    y[5] = alpha_t[alpha_t.shape[0] - 1]


@numba.njit(cache=True)
def pipe_steps(m, alpha_a, beta_a, alpha_t, beta_t, u, c, dev_a, dev_t, y):
    """m steps of :func:`pipe_step` (or :func:`deviated_pipe_step` if dev_a has rows) with
    the inputs u = (V_L, Omega_L, H_0, Omega_0) held, constants c (:data:`CONSTANTS`) and
    the deviated-well records dev_a, dev_t (empty (0, 0) arrays: the vertical pipe of
    (5.2b)); y as :func:`write_outputs`.

    Returns the number of steps taken: -1 (nothing done) if an input is not finite, m on
    success, k < m if step k + 1 gave a non-finite W_L, T_L, T_0 or V_0 (it is taken; y
    holds its outputs).
    """
    V_L, Omega_L, H_0, Omega_0 = u[0], u[1], u[2], u[3]
    if not (math.isfinite(V_L) and math.isfinite(Omega_L) and math.isfinite(H_0)
            and math.isfinite(Omega_0)):
        return -1
    Z_a, Z_t = c[Z_A], c[Z_T]
    for k in range(m):
        W_L, T_L, T_0, V_0 = pipe_update(alpha_a, beta_a, alpha_t, beta_t, V_L, Omega_L, H_0,
                                         Omega_0, c, dev_a, dev_t)
        if not (math.isfinite(W_L) and math.isfinite(T_L) and math.isfinite(T_0)
                and math.isfinite(V_0)):
            write_outputs(alpha_a, beta_a, alpha_t, beta_t, Z_a, Z_t, y)
            return k
    write_outputs(alpha_a, beta_a, alpha_t, beta_t, Z_a, Z_t, y)
    return m


# --- steady state (Appendix C.1) -----------------------------------------------------

@numba.njit(cache=True)
def steady_force(f_0, v_0, k, Z, c, x):
    """Steady force at depth x: f(x) = f(0) - k rho A v_0 x, from (5.2b) / (5.4b).

    rho A = Z_a / c_a (rho J = Z_t / c_t).  Axial: W(x) = -H_0 - k_a rho A V_0 x, so
    W_L0 = -H_0 - k_a rho A V_0 L (the form of (C.7); (C.6) carries a sign slip).
    Torsion: T(x) = T_0 - k_t rho J Omega_0 x, so T_0 = T_L0 + k_t rho J Omega_0 L.
    """
    return f_0 - k * (Z / c) * v_0 * x


@numba.njit(cache=True)
def steady_family(alpha, beta, v_0, f_0, k, Z, c, dx):
    """Invariants of the steady state v = v_0, f(x_p) = steady_force(f_0, ..., p dx), in place.

    An exact fixed point of :func:`upwind_family` with the boundary conditions it
    satisfies, for every Courant number (see the module docstring).
    """
    for p in range(alpha.shape[0]):
        f = steady_force(f_0, v_0, k, Z, c, p * dx)
        alpha[p] = v_0 + f / Z
        beta[p] = v_0 - f / Z


@numba.njit(cache=True)
def steady_state(alpha_a, beta_a, alpha_t, beta_t, top, axial, torsion):
    """Steady drilling state of the pipe (Appendix C.1), in place.

    Uniform V = V_0 with W(0) = -H_0 (5.5a), uniform Omega = Omega_0 with surface torque
    T(0) = T_0; the bottom conditions then hold with V_L = V_0, Omega_L = Omega_0.
    top = (V_0, H_0, Omega_0, T_0); axial = (k_a, Z_a, c_a, dx_a) and torsion = (k_t,
    Z_t, c_t, dx_t) are each family's damping, impedance, wave speed and node spacing, as
    :func:`steady_family` takes them.
    """
    V_0, H_0, Omega_0, T_0 = top
    steady_family(alpha_a, beta_a, V_0, -H_0, axial[0], axial[1], axial[2], axial[3])
    steady_family(alpha_t, beta_t, Omega_0, T_0, torsion[0], torsion[1], torsion[2], torsion[3])


# --- energy ----------------------------------------------------------------------------

@numba.njit(cache=True)
def family_energy(alpha, beta, Z, c, dx):
    """Stored energy of one family, trapezoidal rule of Z (alpha^2 + beta^2) / (4 c).

    Equals the integral of rho A V^2/2 + W^2/(2 A E) (rho J Omega^2/2 + T^2/(2 J G)) [J].
    """
    N = alpha.shape[0] - 1
    s = 0.5 * (alpha[0] ** 2 + beta[0] ** 2 + alpha[N] ** 2 + beta[N] ** 2)
    for p in range(1, N):
        s += alpha[p] ** 2 + beta[p] ** 2
    return Z / (4.0 * c) * s * dx


@numba.njit(cache=True)
def family_dissipation(alpha, beta, k, Z, c, dx):
    """Dissipated power of one family, trapezoidal rule of k rho A v^2 (k rho J Omega^2) [W].

    The damping terms of (5.2b) / (5.4b); rho A = Z / c.
    """
    N = alpha.shape[0] - 1
    s = 0.5 * (velocity(alpha[0], beta[0]) ** 2 + velocity(alpha[N], beta[N]) ** 2)
    for p in range(1, N):
        s += velocity(alpha[p], beta[p]) ** 2
    return k * Z / c * s * dx

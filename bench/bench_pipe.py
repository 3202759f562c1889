"""Cost per step of the drill-pipe kernel pipe_step and the cut-surface kernel transport_step.

Both kernels are timed inside one compiled loop, as the monolithic solver calls them, at
the chapter-5 nominal point (L = 1000 m, dt = 1 ms: N_a = 200, N_t = 322; 60 rpm, n = 6:
166 cut-surface cells), starting from their steady states (fixed points, so the values
stay of order one: no decay into subnormal numbers).  For reference it also times
pipe_step called from Python and PipeStepper.step, which add the call overhead.  Each
figure is the best of several batches (the machine may be shared).

    python3 bench/bench_pipe.py
"""
from __future__ import annotations

import math
import time

import numba
import numpy as np

from drillcosim.fmus.bitrock.transport import n_theta_courant_one, steady_depth_of_cut, steady_profile, \
    transport_step
from drillcosim.fmus.drillpipe import kernels
from drillcosim.fmus.drillpipe.params import DrillPipeParams, RigInputs
from drillcosim.fmus.drillpipe.stepper import PipeStepper

BATCHES = 7
V_0 = 0.01  # chosen: a bit speed of order 1 cm/s; the cost does not depend on it [m/s]
T_0 = 1e4   # chosen: surface torque of the steady state; the cost does not depend on it [N m]
N_BLADES = 6  # Table B.2


@numba.njit
def _pipe_loop(alpha_a, beta_a, alpha_t, beta_t, n, V_L, Omega_L, H_0, Omega_0, c):
    W = 0.0
    for _ in range(n):
        W += kernels.pipe_step(alpha_a, beta_a, alpha_t, beta_t, V_L, Omega_L, H_0, Omega_0,
                               c)[0]
    return W


@numba.njit
def _transport_loop(upsilon, n, v_b, omega_b, dt, n_blades):
    m = 0
    for _ in range(n):
        m += transport_step(upsilon, v_b, omega_b, dt, n_blades)
    return m



def best_ns(run, n: int) -> float:
    """Best time per call over BATCHES batches of n calls of run(n) [ns]."""
    run(10)  # compile / warm up
    best = math.inf
    for _ in range(BATCHES):
        t = time.perf_counter()
        run(n)
        best = min(best, (time.perf_counter() - t) / n)
    return best * 1e9


def main():
    pipe, rig = DrillPipeParams(), RigInputs()
    s = PipeStepper.from_steady_state(pipe, V_0, rig.H_0, rig.Omega_0, T_0)
    g = s.grid
    arrays = (s.alpha_a, s.beta_a, s.alpha_t, s.beta_t)
    inputs = (V_0, rig.Omega_0, rig.H_0, rig.Omega_0)
    consts = (s.constants(g.dt),)

    n_theta = n_theta_courant_one(rig.Omega_0, N_BLADES, g.dt)
    upsilon = np.empty(n_theta + 1)
    steady_profile(upsilon, steady_depth_of_cut(V_0, rig.Omega_0, N_BLADES))

    t_pipe = best_ns(lambda n: _pipe_loop(*arrays, n, *inputs, *consts), 200_000)
    t_cut = best_ns(lambda n: _transport_loop(upsilon, n, V_0, rig.Omega_0, g.dt, N_BLADES),
                    200_000)
    t_pipe_py = best_ns(lambda n: [kernels.pipe_step(*arrays, *inputs, *consts)
                                   for _ in range(n)], 20_000)
    t_stepper = best_ns(lambda n: [s.step(*inputs) for _ in range(n)], 20_000)

    dt_ns = g.dt * 1e9
    print(f"grid: N_a = {g.N_a} (C_a = {g.C_a:.6g}), N_t = {g.N_t} (C_t = {g.C_t:.6g}), "
          f"cut surface N = {n_theta}, dt = {g.dt:g} s")
    print(f"{'kernel':<42}{'ns/step':>10}{'sim/wall at dt':>16}")
    rows = [("pipe_step (compiled loop)", t_pipe),
            ("transport_step (compiled loop)", t_cut),
            ("pipe_step + transport_step", t_pipe + t_cut),
            ("pipe_step called from Python", t_pipe_py),
            ("PipeStepper.step from Python", t_stepper)]
    for name, t in rows:
        print(f"{name:<42}{t:>10.0f}{dt_ns / t:>16.0f}")
    print(f"per node: pipe {t_pipe / (g.N_a + g.N_t):.2f} ns, "
          f"cut surface {t_cut / n_theta:.2f} ns")


if __name__ == "__main__":
    main()

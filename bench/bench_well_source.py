"""Cost per node of the deviated-well source of the drill pipe (drillpipe.deviation).

The pipe of bench/bench_deviated.py (chapter-5 nominal pipe, L = 1000 m, dt = 1 ms, on the
S-shaped path curved on every cell, so weight and wall friction act on all N_a + N_t - 1
free nodes), started from the chapter-5 initial state with its inputs held.  Timed inside
compiled loops, as the monolithic solver calls the kernels:
- vertical step: kernels.pipe_update with empty records (the vertical pipe of (5.2b));
- deviated step: kernels.pipe_update with the survey's records; the source's cost per node
  is (deviated - vertical) / (N_a + N_t - 1);
- disc_prox alone, called node by node: the backward-Euler disc step on a table of trial
  velocities and impulse bounds, half taken from the axial nodes of the running pipe and
  half drawn at random (G / |p| uniform in (0, 1.2)), at the pipe's mass ratio;
- interpolation alone: the other family's velocity and the axial force at every node,
  linearly interpolated with the records' indices and weights (what well_source gathers:
  deviation._interpolations where the tree has it, else the same values four indexed
  loads each);
- floor: a compiled loop of square roots and one of divisions, each in place (LLVM packs
  the square roots into SIMD instructions; it leaves the division scalar), per value, on
  an array of the pipe's node count:
  the least the source can cost per node is two square roots (the normal force N and the
  momentum |p|) and one division (the new velocity), whatever the Newton count.
Each figure is the best of BATCHES batches (the machine may be shared).

    python3 bench/bench_well_source.py                 ns per node of each part
    python3 bench/bench_well_source.py --against DIR   the same cases against the source
                                                       tree DIR, interleaved (bench/against.py)
"""
from __future__ import annotations

import argparse
import dataclasses
import time

import numba
import numpy as np

from drillcosim.fmus.drillpipe import deviation, kernels
from drillcosim.fmus.drillpipe.survey import survey, survey_json
from drillcosim.presets import chapter5
from drillcosim.solvers.chapter5 import initial_model

BATCHES = 7
STEPS = 2000         # chosen: pipe steps per batch (~ms each, above the timer's resolution)
PROX_CALLS = 200000  # chosen: disc_prox calls per batch
S_PATH = survey_json(survey([0.0, 500.0, 1000.0], [0.0, 20.0, 0.0]))   # bench_deviated.py's


@numba.njit
def _steps(n, alpha_a, beta_a, alpha_t, beta_t, u, c, dev_a, dev_t):
    W = 0.0
    for _ in range(n):
        W += kernels.pipe_update(alpha_a, beta_a, alpha_t, beta_t, u[0], u[1], u[2], u[3], c,
                                 dev_a, dev_t)[0]
    return W


@numba.njit
def _prox(reps, table, rho, out):
    for _ in range(reps):
        for i in range(table.shape[1]):
            out[0, i], out[1, i] = deviation.disc_prox(table[0, i], table[1, i], table[2, i],
                                                       rho)
    return out[0, 0]


@numba.njit
def _interpolate_rows(n, alpha_a, beta_a, alpha_t, beta_t, c, dev_a, dev_t, out):
    """The interpolations of a tree with deviation._interpolations (out unused)."""
    for _ in range(n):
        deviation._interpolations(alpha_a, beta_a, alpha_t, beta_t, c, dev_a, dev_t)
    return 0.0


@numba.njit
def _interpolate_loads(n, alpha_a, beta_a, alpha_t, beta_t, c, dev_a, dev_t, out):
    """The gathers of well_source: Omega at the axial nodes, V and W at the torsional ones."""
    ja, ta = deviation.A_J, deviation.A_TH
    jt, tt = deviation.T_J, deviation.T_TH
    for _ in range(n):
        for p in range(alpha_a.shape[0] - 1):
            j = int(dev_a[ja, p])
            th = dev_a[ta, p]
            out[0, p] = c[9] * 0.5 * ((1.0 - th) * (alpha_t[j] + beta_t[j])
                                      + th * (alpha_t[j + 1] + beta_t[j + 1]))
        for q in range(1, alpha_t.shape[0] - 1):
            j = int(dev_t[jt, q])
            th = dev_t[tt, q]
            out[1, q] = 0.5 * ((1.0 - th) * (alpha_a[j] + beta_a[j])
                               + th * (alpha_a[j + 1] + beta_a[j + 1]))
            out[2, q] = -0.5 * c[5] * ((1.0 - th) * (alpha_a[j] - beta_a[j])
                                       + th * (alpha_a[j + 1] - beta_a[j + 1]))
    return out[0, 0]


def _pipe(deviated: bool):
    vertical = chapter5(model="BM")
    system = vertical if not deviated else dataclasses.replace(
        vertical, pipe=dataclasses.replace(vertical.pipe, survey=S_PATH))
    model = initial_model(system)
    u = np.array([model.steady.V_0, model.steady.Omega_0, model.H_0, system.rig.Omega_0])
    return model.pipe, u


def _prox_table(pipe, u):
    """Trial velocities and bounds (rows v_a, v_t, G) of disc_prox: the nodes of the running
    deviated pipe after one second, then as many drawn at random over the records' range."""
    c = pipe.constants(pipe.grid.dt)
    _steps(1000, pipe.alpha_a, pipe.beta_a, pipe.alpha_t, pipe.beta_t, u, c, pipe.dev_a,
           pipe.dev_t)
    V, Omega, W = pipe.V()[:-1], pipe.Omega(), pipe.W()
    j, th = pipe.dev_a[deviation.A_J].astype(int)[:-1], pipe.dev_a[deviation.A_TH][:-1]
    v_t = c[9] * ((1 - th) * Omega[j] + th * Omega[j + 1])
    da = pipe.dev_a
    N = np.hypot(-W[:-1] * da[deviation.A_KH, :-1] - da[deviation.A_WSIN, :-1],
                 -W[:-1] * da[deviation.A_KR, :-1])
    G = c[2] * c[7] * N
    rng = np.random.default_rng(1)
    n = V.size
    v_a_r, v_t_r = rng.normal(size=(2, n))
    G_r = rng.uniform(0.0, 1.2, n) * np.hypot(v_a_r, c[8] * v_t_r)
    table = np.vstack([np.concatenate([V + c[2] * da[deviation.A_GCOS, :-1], v_a_r]),
                       np.concatenate([v_t, v_t_r]), np.concatenate([G, G_r])])
    return np.ascontiguousarray(table), float(c[8])


@numba.njit
def _sqrt_in_place(reps, x):
    for _ in range(reps):
        for i in range(x.shape[0]):
            x[i] = np.sqrt(x[i] + 1.0)   # stays in [1, 2]: x -> sqrt(x + 1) has the fixed point 1.618
    return x[0]


@numba.njit
def _divide_in_place(reps, x):
    for _ in range(reps):
        for i in range(x.shape[0]):
            x[i] = 1.0 + 1.0 / x[i]      # the same fixed point
    return x[0]


def comparison_cases() -> dict:
    """{label: run(warm_up) -> (nodes, wall seconds, status)} (bench/against.py)."""
    cases = {}
    for name, deviated in (("vertical step", False), ("deviated step", True)):
        pipe, u = _pipe(deviated)
        nodes = pipe.grid.N_a + pipe.grid.N_t - 1

        def step(warm_up, pipe=pipe, u=u, nodes=nodes):
            c = pipe.constants(pipe.grid.dt)
            n = 1 if warm_up else STEPS
            t0 = time.perf_counter()
            _steps(n, pipe.alpha_a, pipe.beta_a, pipe.alpha_t, pipe.beta_t, u, c, pipe.dev_a,
                   pipe.dev_t)
            return n * nodes, time.perf_counter() - t0, "ok"
        cases[name] = step
    pipe, u = _pipe(True)
    table, rho = _prox_table(pipe, u)
    out = np.empty((2, table.shape[1]))

    def prox(warm_up):
        reps = 1 if warm_up else max(1, PROX_CALLS // table.shape[1])
        t0 = time.perf_counter()
        _prox(reps, table, rho, out)
        return reps * table.shape[1], time.perf_counter() - t0, "ok"
    cases["disc_prox"] = prox
    gathered = np.empty((3, max(pipe.grid.N_a, pipe.grid.N_t) + 1))
    _interpolate = (_interpolate_rows if hasattr(deviation, "_interpolations")
                    else _interpolate_loads)

    def interpolation(warm_up):
        n = 1 if warm_up else STEPS
        t0 = time.perf_counter()
        _interpolate(n, pipe.alpha_a, pipe.beta_a, pipe.alpha_t, pipe.beta_t,
                     pipe.constants(pipe.grid.dt), pipe.dev_a, pipe.dev_t, gathered)
        return n * (pipe.grid.N_a + pipe.grid.N_t - 1), time.perf_counter() - t0, "ok"
    cases["interpolation"] = interpolation
    values = np.linspace(1.0, 2.0, pipe.grid.N_a + pipe.grid.N_t - 1)
    for name, kernel in (("floor: sqrt", _sqrt_in_place), ("floor: divide", _divide_in_place)):
        def floor(warm_up, kernel=kernel):
            n = 1 if warm_up else STEPS
            t0 = time.perf_counter()
            kernel(n, values)
            return n * values.shape[0], time.perf_counter() - t0, "ok"
        cases[name] = floor
    return cases


def main() -> None:
    cases = comparison_cases()
    best = {}
    for label, run in cases.items():
        run(True)
        best[label] = min(wall / nodes for nodes, wall, _ in
                          (run(False) for _ in range(BATCHES))) * 1e9
    pipe, _ = _pipe(True)
    print(f"N_a = {pipe.grid.N_a}, N_t = {pipe.grid.N_t}: "
          f"{pipe.grid.N_a + pipe.grid.N_t - 1} nodes with a source; ns per node (best of "
          f"{BATCHES}):")
    for label, ns in best.items():
        print(f"  {label:15s} {ns:8.2f}")
    print(f"  source per node (deviated - vertical step) "
          f"{best['deviated step'] - best['vertical step']:8.2f}")
    floor = 2 * best["floor: sqrt"] + best["floor: divide"]
    print(f"  floor of any per-node source (2 sqrt + 1 divide) {floor:8.2f}: the "
          f"deviated step at least {best['vertical step'] + floor:.2f}, at most "
          f"{best['vertical step'] / (best['vertical step'] + floor):.2f} of the vertical "
          f"step's speed")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    from against import add_options
    add_options(parser)
    args = parser.parse_args()
    if args.against:
        from against import compare
        compare(__file__, args.against, args.rounds)
    else:
        main()

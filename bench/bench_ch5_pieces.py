"""Cost of each per-step piece of the chapter-5 monolithic loop, this tree against another.

    python3 bench/bench_ch5_pieces.py --against DIR

Each piece runs in a compiled loop of its own, on the same inputs in both trees: the
steady state of the chapter-5 nominal point (the AST model's BHA; BM for the BHA step
too), rebuilt before every run, so that the pieces stay at a fixed point and the trees
start from the same numbers:

- pipe step: kernels.pipe_update (or, in a tree without it, pipe_step with seven scalars);
- cut-surface step: transport.transport_step;
- interface law: stepper.interface_law, in the argument form the tree has (packed rows,
  bit array and table, or the 15 separate arguments);
- BHA step: moreau.wearflat_step (or the older kernels.bm_step / ast_step);
- the constant arrays of the pipe, the bit and the BHA passed as the tree's loop reads
  them (tuples where it freezes them, drillcosim.fmus.common.registers);
- and the whole loop, solvers.chapter5.simulate from the perturbed steady state
  (initial_model's dV_b) over 20 s, recorded every 10 ms, as bench_chapter5.py --against
  runs it over 60 s on wall time.

The trees alternate in worker processes (bench/against.py) and the time is the worker's
CPU time, not wall time (chosen: the machine is shared, and CPU time leaves out the
time other jobs hold the core; cache and frequency effects remain, so the per-round
ratios still scatter).  Prints steps per CPU second of either tree and the median of
the per-round ratios this / other (above 1 this tree is faster).
"""
from __future__ import annotations

import argparse
import inspect
import time

import numpy as np
from numba import njit

RATE_LABEL = "steps per CPU second"
STEPS = {"pipe step": 20_000, "cut-surface step": 100_000, "interface law": 200_000,
         "BHA step BM": 200_000, "BHA step AST": 200_000, "loop BM": 20_000,
         "loop AST": 20_000}
"""Steps per run (chosen: 5-20 ms of CPU time per run at the costs of the loop)."""


def _as_loop_reads(c):
    """The constant array c as the tree's chapter-5 loop reads it: a tuple in a tree whose
    loop freezes its constants (drillcosim.fmus.common.registers), else the array."""
    try:
        from drillcosim.fmus.common.registers import frozen  # noqa: F401
    except ImportError:
        return c
    return tuple(float(x) for x in c)


def _model(name: str):
    from drillcosim.presets import chapter5
    from drillcosim.solvers.chapter5 import initial_model
    system = chapter5(model=name)
    return system, initial_model(system, dV_b=0.0)


def _pipe_case():
    from drillcosim.fmus.drillpipe import kernels
    if hasattr(kernels, "pipe_update"):
        step = kernels.pipe_update

        @njit
        def loop(m, aa, ba, at, bt, V_L, O_L, H_0, O_0, c, dev_a, dev_t):
            s = 0.0
            for _ in range(m):
                s += step(aa, ba, at, bt, V_L, O_L, H_0, O_0, c, dev_a, dev_t)[0]
            return s
    else:
        step = kernels.pipe_step

        @njit
        def loop(m, aa, ba, at, bt, V_L, O_L, H_0, O_0, c, dev_a, dev_t):
            s = 0.0
            C_a, C_t, dt, k_a, k_t, Z_a, Z_t = c[0], c[1], c[2], c[3], c[4], c[5], c[6]
            for _ in range(m):
                s += step(aa, ba, at, bt, V_L, O_L, H_0, O_0, C_a, C_t, dt, k_a, k_t, Z_a,
                          Z_t)[0]
            return s

    def args():
        system, model = _model("AST")
        p, g, pp = model.pipe, model.pipe.grid, system.pipe
        c = np.array([g.C_a, g.C_t, g.dt, pp.k_a, pp.k_t, pp.Z_a, pp.Z_t] + [0.0] * 6)
        empty = np.zeros((0, 0))
        return (p.alpha_a, p.beta_a, p.alpha_t, p.beta_t, model.steady.V_0,
                model.steady.Omega_0, system.rig.H_0, system.rig.Omega_0, _as_loop_reads(c),
                empty, empty)
    return loop, args


def _transport_case():
    from drillcosim.fmus.bitrock.transport import transport_step

    @njit
    def loop(m, upsilon, V_b, Omega_b, dt, n):
        s = 0
        for _ in range(m):
            s += transport_step(upsilon, V_b, Omega_b, dt, n)
        return s

    def args():
        system, model = _model("AST")
        return (model.bitrock.cut.upsilon, model.steady.V_0, model.steady.Omega_0, model.dt,
                float(system.bitrock.bit.n))
    return loop, args


def _law_case():
    from drillcosim.fmus.bitrock.stepper import interface_law
    packed = len(inspect.signature(interface_law.py_func).parameters) == 5
    if packed:
        @njit
        def loop(m, U_b, d, law):
            rows, c, tab = law
            s = 0.0
            for k in range(m):
                s += interface_law(U_b + k * 1e-9, d, rows, c, tab)[0]
            return s
    else:
        @njit
        def loop(m, U_b, d, law):
            L, eps, sigma, mu, b, a, n, l_n, zeta_star, xi, u_tab, thz_tab, thx_tab = law
            s = 0.0
            for k in range(m):
                s += interface_law(U_b + k * 1e-9, d, L, eps, sigma, mu, b, a, n, l_n,
                                   zeta_star, xi, u_tab, thz_tab, thx_tab)[0]
            return s

    def args():
        _, model = _model("AST")
        br = model.bitrock
        if packed:
            law = (br.formation, _as_loop_reads(br.c), br.table)
        else:
            f, c, t = br.formation, br.consts, br.table
            law = (f.L, f.eps, f.sigma, f.mu, br.b, c.a, c.n, c.l_n, c.zeta_star, c.xi,
                   t.u_tab, t.thz_tab, t.thx_tab)
        return 0.0, br.d, law
    return loop, args


def _bha_inputs(model):
    br, pipe = model.bitrock, model.pipe
    return (pipe.W_L, pipe.T_L, br.W_c, br.T_c, br.W_f_max, br.f_ratio)


def _bha(name: str):
    try:
        from drillcosim.fmus.bha_ast.moreau import wearflat_step
    except ImportError:
        wearflat_step = None
    if wearflat_step is not None:
        @njit
        def loop(m, dt, bha, f):
            c, Minv, G, q, u, lam = bha
            n = 0
            for _ in range(m):
                n += wearflat_step(dt, c, Minv, G, f, q, u, lam)[0]
            return n

        def args():
            _, model = _model(name)
            b = model.bha
            S = b.bind(model.dt)
            return (model.dt, (_as_loop_reads(b.c), b.K[0], b.K[2], S[0], S[1], S[2]),
                    np.array(_bha_inputs(model)))
        return loop, args
    from drillcosim.fmus.bha_ast.kernels import ast_step, bm_step

    @njit
    def old_loop(m, dt, bha, f):
        ast, Minv, k, q, u, lam = bha
        n = 0
        for _ in range(m):
            if ast:
                n += ast_step(dt, Minv, k[0], k[1], k[2], k[3], k[4], k[5], k[6], f[0], f[1],
                              f[2], f[3], f[4], f[5], k[7], int(k[8]), q, u, lam)[0]
            else:
                n += bm_step(dt, k[0], k[1], k[2], k[3], f[0], f[1], f[2], f[3], f[4], f[5],
                             k[4], int(k[5]), q, u, lam)[0]
        return n

    def old_args():
        _, model = _model(name)
        b, p = model.bha, model.bha.params
        if b.ast:
            k = [p.alpha, p.K_b, p.D_b, p.D_phi_a, p.D_phi_b, p.M_a * p.g, p.M_b * p.g,
                 p.prox_tol, p.prox_max_iter]
        else:
            k = [p.M, p.I, p.D_phi, p.M * p.g, p.prox_tol, p.prox_max_iter]
        return (model.dt, (b.ast, b.Minv, np.array(k), b.q, b.u, b.lam),
                np.array(_bha_inputs(model)))
    return old_loop, old_args


def _loop(name: str):
    from drillcosim.presets import chapter5
    from drillcosim.solvers.chapter5 import initial_model, simulate

    def loop(m, model):
        result = simulate(model, m * model.dt, 0.01)
        assert result.status == "ok", result.message

    def args():
        return (initial_model(chapter5(model=name)),)
    return loop, args


def comparison_cases() -> dict:
    """The pieces as bench/against.py runs them: (steps, CPU seconds, status)."""
    pieces = {"pipe step": _pipe_case(), "cut-surface step": _transport_case(),
              "interface law": _law_case(), "BHA step BM": _bha("BM"),
              "BHA step AST": _bha("AST"), "loop BM": _loop("BM"), "loop AST": _loop("AST")}

    def case(label):
        loop, args = pieces[label]

        def go(warm_up: bool):
            steps = 10 if warm_up else STEPS[label]
            a = args()
            t0 = time.thread_time()
            loop(steps, *a)
            return steps, time.thread_time() - t0, "ok"
        return go
    return {label: case(label) for label in pieces}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    from against import add_options, compare
    add_options(parser, required=True)
    args = parser.parse_args()
    compare(__file__, args.against, args.rounds)

"""Where the lumped solver's time goes: its pieces timed on identical inputs, this tree
against another source tree, interleaved (bench/against.py).

    python3 bench/bench_lumped_pieces.py --against DIR [--only TEXT]

Pieces, timed in thread CPU time (the machine is shared: time spent descheduled is not
counted) and printed as steps per second with the median per-round ratio this/other:

- ``step``: the BHA's Moreau step alone (BM, AST: wear-flat only; AST with the stabilizer
  discs of chapter 2 at Theta = 90 deg, Delta = 1) over the steps of a T_SIM run replayed
  from one recording: each step starts from the recorded state and multipliers of its
  start and takes the recorded inputs held over it, so both trees step the same inputs
  whatever their own trajectories.  This tree records them once (the parent process);
  both workers read the file.
- ``loop``: the whole run (drillcosim.solvers.lumped.simulate), recorded every step and
  only at its end (stride = the run's steps): the difference is the cost of the rows.

A tree without drillcosim.fmus.bha_ast.moreau (such as commit 526a0e8) steps its
spatial.bm_lumped_step / ast_lumped_step instead, with the same constants, as its loop
called them.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit

T_SIM = 100.0
REPEAT = 4          # chosen: replays of the recording per timing (~10-40 ms each)
SYSTEMS = {"BM": ("BM", 0.0), "AST": ("AST", 0.0), "AST discs": ("AST", 90.0)}
INPUTS_ENV = "DRILLCOSIM_BENCH_PIECES_INPUTS"
ONLY_ENV = "DRILLCOSIM_BENCH_PIECES_ONLY"

try:
    from drillcosim.fmus.bha_ast.moreau import bha_constants, bha_matrices, bha_step
except ImportError:         # the tree before moreau.py
    bha_step = None


def _system(name):
    from drillcosim.presets import chapter2
    model, theta = SYSTEMS[name]
    return chapter2(model, Theta_deg=theta, Delta=1.0)


def record_inputs(path: Path) -> None:
    """Write, per system, the start state (q, u, lam) and the inputs f of every step of a
    T_SIM run (recorded every step) to ``path`` (.npz)."""
    from drillcosim.solvers.lumped import simulate
    arrays = {}
    for name, (model, _) in SYSTEMS.items():
        r = simulate(_system(name), T_SIM).record
        lam = np.stack([-r["W_f"], -r["T_f"], r["lambda_T_a"], r["lambda_T_t"],
                        r["lambda_T_ba"], r["lambda_T_bt"]], axis=1)
        if model == "AST":
            q = np.stack([r["U"], r["U_b"], r["Phi_b"]], axis=1)
            u = np.stack([r["V"], r["V_b"], r["Omega_b"]], axis=1)
        else:
            q = np.stack([r["U_b"], r["Phi_b"]], axis=1)
            u = np.stack([r["V_b"], r["Omega_b"]], axis=1)
            lam = lam[:, :4]
        f = np.stack([r[k] for k in ("W_L", "T_L", "W_c", "T_c", "W_f_max", "f_ratio")], axis=1)
        arrays.update({f"{name}/q": q[:-1], f"{name}/u": u[:-1], f"{name}/lam": lam[:-1],
                       f"{name}/f": f[1:]})
    np.savez(path, **arrays)


@njit
def _replay(dt, c, Minv, Wc, G, rec, repeat):
    """moreau.bha_step from each recorded start state rec = (Q, U, LAM, F) with its
    inputs; returns the sum of sweeps (a failed step counts 2^40)."""
    Q, U, LAM, F = rec
    nq, nl = Q.shape[1], LAM.shape[1]
    q, u, lam, f = np.empty(nq), np.empty(nq), np.empty(nl), np.empty(6)
    gam, H = np.empty(nl), np.empty(nq)
    total = 0
    for _ in range(repeat):
        for k in range(Q.shape[0]):
            q[:] = Q[k]
            u[:] = U[k]
            lam[:] = LAM[k]
            f[:] = F[k]
            sweeps, _, ok = bha_step(dt, c, Minv, Wc, G, f, q, u, lam, gam, H)
            total += sweeps if ok else 1 << 40
    return total


def _old_replay():
    """_replay for the tree before moreau.py: its lumped steps, as its _run called them,
    with k = (alpha, K_b, D_b, D_phi_a, D_phi_b, W_bs, rho_1, rho_2, tol, max_iter,
    max_sweeps)."""
    from drillcosim.fmus.bha_ast.spatial import ast_lumped_step, bm_lumped_step

    @njit
    def replay(dt, k, Minv, Wc, G, rec, repeat):
        Q, U, LAM, F = rec
        nq, nl = Q.shape[1], LAM.shape[1]
        q, u, lam = np.empty(nq), np.empty(nq), np.empty(nl)
        gam, H = np.empty(nl), np.empty(nq)
        total = 0
        mi, ms = int(k[9]), int(k[10])
        for _ in range(repeat):
            for j in range(Q.shape[0]):
                q[:] = Q[j]
                u[:] = U[j]
                lam[:] = LAM[j]
                f = F[j]
                if nq == 3:
                    sweeps, ok = ast_lumped_step(
                        dt, Minv, Wc, G, k[0], k[1], k[2], k[3], k[4], 0.0, k[5], f[0], f[1],
                        f[2], f[3], f[4], f[5], k[6], k[7], k[8], mi, ms, q, u, lam, H, gam)
                else:
                    sweeps, ok = bm_lumped_step(dt, Minv, Wc, G, k[3] + k[4], 0.0, f[0], f[1],
                                                f[2], f[3], f[4], f[5], k[6], k[8], mi, ms, q,
                                                u, lam, H, gam)
                total += sweeps if ok else 1 << 40
        return total
    return replay


def _step_case(name, inputs):
    """The replay of system ``name`` in this process's tree, as a comparison case."""
    from drillcosim.fmus.bha_ast.spatial import disc_radii
    from drillcosim.solvers.lumped import DT, weights
    s = _system(name)
    rec = tuple(np.ascontiguousarray(inputs[f"{name}/{k}"]) for k in ("q", "u", "lam", "f"))
    rho = disc_radii(s.bha.model, s.stabilizer, s.bha.g)
    W_bs = weights(s)[1]
    if bha_step is not None:
        c = bha_constants(s.bha, 0.0, W_bs, rho)
        Minv, Wc, G = bha_matrices(s.bha, s.stabilizer.R, DT)
        replay = _replay
    else:
        from drillcosim.fmus.bha_ast.spatial import MAX_SWEEPS, lumped_matrices
        p = s.bha
        c = np.array([p.alpha, p.K_b, p.D_b, p.D_phi_a, p.D_phi_b, W_bs, *rho, p.prox_tol,
                      p.prox_max_iter, MAX_SWEEPS])
        Minv, Wc, G = lumped_matrices(p, s.stabilizer.R, DT)
        replay = _old_replay()

    def go(warm_up: bool):
        t0 = time.thread_time()
        total = replay(DT, c, Minv, Wc, G, rec, 1 if warm_up else REPEAT)
        wall = time.thread_time() - t0
        return REPEAT * rec[0].shape[0], wall, "ok" if total < 1 << 40 else "step failed"
    return go


def _loop_case(name, every_step):
    """simulate of system ``name`` recorded every step or only at the end."""
    from drillcosim.solvers.lumped import DT, simulate
    s = _system(name)

    def go(warm_up: bool):
        t_end = 1.0 if warm_up else T_SIM
        t0 = time.thread_time()
        r = simulate(s, t_end, record_every=1 if every_step else round(t_end / DT))
        return round(t_end / DT), time.thread_time() - t0, "ok" if r.ok else r.message
    return go


def comparison_cases() -> dict:
    """{label: run} for bench/against.py; the recording is read from $INPUTS_ENV."""
    inputs = np.load(os.environ[INPUTS_ENV])
    cases = {}
    for name in SYSTEMS:
        cases[f"step {name:<10} [steps/s]        "] = _step_case(name, inputs)
    for name in SYSTEMS:
        for every, label in ((True, "every step"), (False, "at the end")):
            cases[f"loop {name:<10} record {label:<10}"] = _loop_case(name, every)
    only = os.environ.get(ONLY_ENV, "")
    return {label: run for label, run in cases.items() if only in label}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    from against import add_options
    add_options(parser, required=True)
    parser.add_argument("--only", default="", help="run the cases whose label contains this")
    args = parser.parse_args()
    os.environ[ONLY_ENV] = args.only
    from against import compare, import_tree
    import_tree(Path(__file__).resolve().parents[1])
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "inputs.npz"
        record_inputs(path)
        os.environ[INPUTS_ENV] = str(path)
        compare(__file__, args.against, args.rounds)


if __name__ == "__main__":
    main()

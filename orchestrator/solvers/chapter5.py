"""Monolithic solver of the distributed model (chapter 5): the three components in one loop.

Each step of length dt (the PDE step) runs, in the exchange order of the co-simulation
(pipe -> bit-rock -> BHA, Algorithm 5.1 read from its step 8 on):

1. pipe (steps 8, 9, 1, 2): upwind update of the Riemann invariants with the interface
   velocities V_L, Omega_L of the last BHA step, boundary conditions, W_L and T_L (5.43);
2. bit-rock (steps 10, 3): cut-surface transport with the last bit velocities (5.44), then
   d = n d_n and the interface law at U_b (5.8, 5.11 / 4.8-4.20);
3. BHA (steps 4-7): Moreau midpoint step with the wear-flat prox (5.36-5.41), giving the
   velocities used by the next pipe and bit-rock steps (5.42 / 5.45-5.46).

Regimes the laws exclude are counted, not hidden: steps in bit bounce (d < 0 beyond
round-off, :func:`drillcosim.fmus.bitrock.stepper.in_bounce`) and steps that end with the bit turning
backwards (Omega_b < 0, which the thesis does not consider, Sec. 5.3.4.1) are reported in
the run's metadata (``bounce_steps``, ``backward_steps``); a run with either is outside the
validity of the rate-independent laws.

Each step is the components' own per-step function (:func:`~drillcosim.fmus.drillpipe.kernels.pipe_update`,
:func:`~drillcosim.fmus.bitrock.stepper.bitrock_step`, :func:`~drillcosim.fmus.bha_ast.moreau.bha_step`,
which their FMUs' macro kernels loop over) on the arrays of the components' steppers, fed
the others' output vectors, and the record is read from those vectors: this loop is the
co-simulation at macro step dt, and the two agree bit for bit.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np
from numba import njit

from drillcosim.fmus.bha_ast.moreau import (STEP_BAD_INPUT, STEP_NOT_CONVERGED, STEP_OK,
                                           bha_outputs, bha_step,
                                           interface_omega)
from drillcosim.fmus.bha_ast.slave import BHAComponent
from drillcosim.fmus.bha_ast.stepper import BHAStepper
from drillcosim.fmus.bitrock.slave import BitRockComponent
from drillcosim.fmus.bitrock.stepper import BR_OK, BitRockStepper, bitrock_step
from drillcosim.fmus.common.substeps import whole_steps
from drillcosim.fmus.common.validation import ParameterError
from drillcosim.fmus.drillpipe.kernels import pipe_update
from drillcosim.fmus.drillpipe.slave import PipeComponent
from drillcosim.fmus.drillpipe.stepper import PipeStepper
from drillcosim.presets import SystemParams
from drillcosim.cosim.records import RunResult
from drillcosim.solvers.steady_state import SteadyState, steady_state

# Recorded signals, named "component.variable" as the co-simulation records them, and the
# component outputs they are read from (the components' own output vectors).
COLUMNS = ("bha.V_b", "bha.Omega_b", "bha.V_L", "bha.Omega_L", "bha.U_b", "bha.Phi_b",
           "bha.W_f", "bha.T_f", "bha.prox_iter", "bitrock.d", "bitrock.W_c", "bitrock.T_c",
           "bitrock.W_f_max", "bitrock.f_ratio", "bitrock.layer", "pipe.W_L", "pipe.T_L",
           "pipe.T_0", "pipe.V_0")
_OUTPUTS = {"pipe": PipeComponent.outputs, "bitrock": BitRockComponent.outputs,
            "bha": BHAComponent.outputs}
_ORDER = ("pipe", "bitrock", "bha")   # the index of each component's y in the loop
_SOURCES = np.array([(_ORDER.index(c), _OUTPUTS[c].index(v))
                     for c, v in (name.split(".") for name in COLUMNS)], dtype=np.int64)

# Failure codes of the loop: the component that failed, its status in the second digit.
PIPE_FAILED, BITROCK_FAILED, BHA_FAILED = 1, 2, 3


@dataclass
class DistributedModel:
    """The three component steppers of a chapter-5 system, at its initial state."""

    system: SystemParams
    steady: SteadyState
    pipe: PipeStepper
    bitrock: BitRockStepper
    bha: BHAStepper

    @property
    def dt(self) -> float:
        return self.pipe.grid.dt


def initial_model(system: SystemParams, dV_b: float = 1e-4) -> DistributedModel:
    """Steady state of Appendix C.1 (C.1-C.12) plus an axial velocity perturbation dV_b.

    dV_b [m/s] is added to the BHA's velocities (V_b and V_L): chosen small (1e-4 m/s,
    ~1.4% of the nominal V_0) so that an unstable steady state leaves along its own modes.
    """
    if system.bitrock.doc_model != "transport":
        raise ParameterError(f"BitRockParams.doc_model = {system.bitrock.doc_model!r}: the "
                             f"distributed model uses 'transport' (5.13)")
    ss = steady_state(system.pipe, system.bha, system.bitrock, system.rig)
    pipe = PipeStepper.from_steady_state(system.pipe, ss.V_0, system.rig.H_0, ss.Omega_0, ss.T_00)
    bitrock = BitRockStepper(system.bitrock, ss.V_0, ss.Omega_0)
    state = ss.bha_state()
    state["V_b"] += dV_b
    state["V_L"] += dV_b
    bha = BHAStepper(system.bha, **state)
    return DistributedModel(system, ss, pipe, bitrock, bha)


@njit(cache=True, inline="always")
def record_row(out, row, sources, py, by, hy):
    """out[row, j] = output sources[j, 1] of the component sources[j, 0] (_ORDER)."""
    for j in range(sources.shape[0]):
        k, i = sources[j, 0], sources[j, 1]
        out[row, j] = py[i] if k == 0 else (by[i] if k == 1 else hy[i])


@njit(cache=True)
def drill_string_steps(n_steps, every, rig, pipe, bitrock, bha, out, sources):
    """The loop of the module doc, one step of each component per dt in the exchange order,
    each fed the others' outputs.  rig = (dt, H_0, Omega_0); pipe = (inv, c, y), bitrock
    = (st, law, y), bha = (K, S, y), the components' kernel arguments.  Records a row every
    ``every`` steps.  Returns (failure code * 10 + the component's status, steps done,
    steps that ended with the bit turning backwards)."""
    dt, H_0, Omega_0 = rig
    (a_a, b_a, a_t, b_t), pc, py = pipe
    (upsilon, ring_t, ring_phi, ring_u, idx, dout), law, by = bitrock
    c, L, eps, sigma, mu, u_tab, thz_tab, thx_tab = law
    (hc, Minv, G), (q, u, lam, saved, gam, used), hy = bha
    record_row(out, 0, sources, py, by, hy)
    backward = 0
    i_b = q.shape[0] - 2
    sweeps, n_iter = 0, 0
    for k in range(n_steps):
        # the BHA's outputs the others take, read from its state (bha_outputs writes all of
        # them where a row is recorded: a division less per step)
        V_b, Omega_b = u[i_b], u[i_b + 1]
        if not pipe_update(a_a, b_a, a_t, b_t, (u[0], interface_omega(hc, u), H_0, Omega_0),
                           pc, py):
            return PIPE_FAILED * 10, k, backward
        status = bitrock_step(True, dt, 0.0, (q[i_b], q[i_b + 1], V_b, Omega_b), upsilon,
                              ring_t, ring_phi, ring_u, idx, dout, c, L, eps, sigma, mu, u_tab,
                              thz_tab, thx_tab, by)
        if status != BR_OK:
            return BITROCK_FAILED * 10 + status, k, backward
        status, sweeps, n_iter = bha_step(False, dt, hc, Minv, G, q, u, lam, saved, gam,
                                          used, (py[0], py[1], by[0], by[1], by[2], by[3]))
        if status != STEP_OK:
            return BHA_FAILED * 10 + status, k, backward
        backward += u[i_b + 1] < 0.0
        if (k + 1) % every == 0:
            bha_outputs(hc, q, u, lam, sweeps, n_iter, hy)
            record_row(out, (k + 1) // every, sources, py, by, hy)
    bha_outputs(hc, q, u, lam, sweeps, n_iter, hy)
    return 0, n_steps, backward


def simulate(model: DistributedModel, t_end: float, dt_out: float | None = None) -> RunResult:
    """Run the monolithic loop from the model's state to t_end, recording every dt_out.

    The steppers' arrays (the pipe's invariants, the cut surface, the BHA state and the
    output vectors) are the loop's state and advance in place; their time counters do not.
    A failed step stops the run: the result has status "failed", a message naming the
    component, the time and the cause, and the rows recorded up to the failure.
    """
    pipe, br, bha, sysp = model.pipe, model.bitrock, model.bha, model.system
    dt = model.dt
    n_steps = whole_steps("t_end", t_end, dt)
    every = 1 if dt_out is None else whole_steps("dt_out", dt_out, dt)
    out = np.full((n_steps // every + 1, len(COLUMNS)), np.nan)
    rig = (dt, sysp.rig.H_0, sysp.rig.Omega_0)
    bounce_0 = br.n_bounce_steps
    t0 = _time.perf_counter()
    code, done, backward = drill_string_steps(
        n_steps, every, rig, (pipe.invariants, pipe.constants, pipe.y),
        br.kernel_args(dt), bha.kernel_args(dt), out, _SOURCES)
    wall = _time.perf_counter() - t0
    rows = done // every + 1
    time = np.arange(rows) * (every * dt)
    values = {name: out[:rows, j].copy() for j, name in enumerate(COLUMNS)}
    g = pipe.grid
    meta = dict(solver="monolithic", model=bha.params.model, dt=dt, dt_out=every * dt,
                t_end=t_end, N_a=g.N_a, N_t=g.N_t, C_a=g.C_a, C_t=g.C_t,
                n_theta=sysp.bitrock.n_theta, bounce_steps=br.n_bounce_steps - bounce_0,
                backward_steps=int(backward), steps=int(done))
    if code == 0:
        return RunResult(time, values, metadata=meta, timing=dict(total=wall))
    message = f"{_failure(code, model, done)}; results kept up to t = {time[-1]:.6g} s"
    return RunResult(time, values, status="failed", message=message, metadata=meta,
                     timing=dict(total=wall))


def _failure(code: int, model: DistributedModel, done: int) -> str:
    """The cause of a failed step ``done + 1``: component, time, what failed, BHA state."""
    dt, bha = model.dt, model.bha
    t_fail = (done + 1) * dt
    component, status = divmod(code, 10)
    state = f"BHA state U = {bha.q.tolist()!r}, V = {bha.u.tolist()!r}"
    if component == PIPE_FAILED:
        return f"drillpipe at t = {t_fail:.6g} s: non-finite outputs {model.pipe.y[:4].tolist()}; {state}"
    if component == BITROCK_FAILED:
        V_b, Omega_b, U_b, Phi_b = bha.y[2:6].tolist()
        return f"{model.bitrock.failure(status, dt, (V_b, Omega_b, U_b, Phi_b), t_fail)}; {state}"
    cause = ("wear-flat prox (5.40) not converged" if status == STEP_NOT_CONVERGED else
             "invalid input (non-finite force)" if status == STEP_BAD_INPUT else
             "non-finite BHA state")
    return f"bha_ast at t = {t_fail:.6g} s: {cause}; {state}"

"""Monolithic solver of the distributed model (chapter 5): the three components in one loop.

Each step of length dt (the PDE step) runs, in the exchange order of the co-simulation
(pipe -> bit-rock -> BHA, Algorithm 5.1 read from its step 8 on):

1. pipe (steps 8, 9, 1, 2): upwind update of the Riemann invariants with the interface
   velocities V_L, Omega_L of the last BHA step, boundary conditions, W_L and T_L (5.43);
2. bit-rock (steps 10, 3): cut-surface transport with the last bit velocities (5.44), then
   d = n d_n and the interface law at U_b (5.8, 5.11 / 4.8-4.20);
3. BHA (steps 4-7): Moreau midpoint step with the wear-flat prox (5.36-5.41), giving the
   velocities used by the next pipe and bit-rock steps (5.42 / 5.45-5.46).

With a top drive (:mod:`drillcosim.fmus.rig`) the step starts with it, as in the
co-simulation's order (:mod:`drillcosim.systems.rig`): one step of its speed controller
loaded by the pipe's surface torque T_0 of the last step, whose rotor speed is the
pipe's Omega_0 in step 1; without one the pipe has the prescribed Omega_0 (5.5b).

Steps in bit bounce (d < 0 beyond round-off, :func:`drillcosim.fmus.bitrock.stepper.in_bounce`;
a modelled regime: lost contact and landing by the interface law) and steps that end with
the bit turning backwards (Omega_b < 0, which the thesis does not consider, Sec. 5.3.4.1,
and which is not modelled) are counted in the run's metadata (``bounce_steps``,
``backward_steps``, out of ``steps``); the run's validity follows the one rule of
:func:`drillcosim.cosim.records.run_validity` (not valid only with backward rotation).

The kernels are the components' own (:mod:`drillcosim.fmus.drillpipe.kernels`,
:mod:`drillcosim.fmus.bitrock.transport`, :mod:`drillcosim.fmus.bitrock.stepper`, :mod:`drillcosim.fmus.bha_ast.kernels`),
and :mod:`drillcosim.fmus.rig.kernels`, stepped on the arrays of the components' steppers, so this loop and the FMU
co-simulation execute the same operations; at macro step = dt they agree to round-off.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np
from numba import njit

from drillcosim.fmus.bha_ast.moreau import N_CONSTANTS as N_BHA_C
from drillcosim.fmus.bha_ast.moreau import N_OUTPUTS, bha_outputs, interface_omega, wearflat_step
from drillcosim.fmus.bha_ast.slave import BHAComponent
from drillcosim.fmus.bha_ast.stepper import BHAStepper
from drillcosim.fmus.bitrock.laws import BIT_N, N_BIT
from drillcosim.fmus.bitrock.stepper import BitRockStepper, in_bounce, interface_law
from drillcosim.fmus.bitrock.transport import MAX_SUBSTEPS, transport_step
from drillcosim.fmus.common.registers import frozen
from drillcosim.fmus.common.substeps import whole_steps
from drillcosim.fmus.common.validation import ParameterError
from drillcosim.fmus.drillpipe.kernels import N_CONSTANTS as N_PIPE, pipe_update
from drillcosim.fmus.drillpipe.stepper import PipeStepper
from drillcosim.fmus.rig.kernels import topdrive_steps
from drillcosim.fmus.rig.slave import TopDriveComponent
from drillcosim.presets import SystemParams
from drillcosim.cosim.conventions import INCLINATION_TOL
from drillcosim.cosim.interrupts import interruptible
from drillcosim.cosim.records import RunResult
from drillcosim.solvers.steady_state import SteadyState, steady_state
from drillcosim.systems.chapter5 import pipe_start, rig_defaults
from drillcosim.systems.rig import loop_topdrive

# Recorded signals, named "component.variable" as the co-simulation records them.
# The BHA's come first, in the order of its output vector (moreau.bha_outputs).
_BHA_COLUMNS = tuple(f"bha.{name}" for name in BHAComponent.outputs)
_NBHA = len(_BHA_COLUMNS)
COLUMNS = _BHA_COLUMNS + ("bitrock.d", "bitrock.W_c", "bitrock.T_c", "bitrock.W_f_max",
                          "bitrock.f_ratio", "bitrock.layer", "pipe.W_L", "pipe.T_L",
                          "pipe.T_0", "pipe.V_0")
_NCOL = len(COLUMNS)
# Recorded with a top drive: its outputs (kernels.topdrive_steps' y), as the co-simulation names them.
TOPDRIVE_COLUMNS = ("topdrive.Omega_0", "topdrive.T_m", "topdrive.saturated")

CHUNK_STEPS = 1 << 16
"""Steps per call of the compiled loop (chosen: ~30 ms of wall time at dt = 1 ms, so a
SIGINT / SIGTERM ends the run within a chunk, at no measurable cost)."""

# Failure codes of the loop and the component each one names.
_STATUS = {1: ("bha_ast", "wear-flat prox (5.40) not converged"),
           2: ("bha_ast", "non-finite BHA state"),
           3: ("bitrock", "cut-surface step rejected (non-finite bit velocity)"),
           4: ("drillpipe", "non-finite interface force or torque"),
           5: ("bitrock", f"the bit turns too fast for the cut surface (more than "
                          f"MAX_SUBSTEPS = {MAX_SUBSTEPS} sub-steps: the bit speed diverged)")}


@dataclass
class DistributedModel:
    """The component steppers of a chapter-5 system, at its initial state: the three of the
    string and, optionally, the top drive with its speed set-point Omega_set [rad/s]."""

    system: SystemParams
    steady: SteadyState
    pipe: PipeStepper
    bitrock: BitRockStepper
    bha: BHAStepper
    topdrive: TopDriveComponent | None = None
    Omega_set: float = math.nan
    H_0: float = math.nan   # the hook-load at the rig (systems.chapter5.pipe_start)

    @property
    def dt(self) -> float:
        return self.pipe.grid.dt


def initial_model(system: SystemParams, dV_b: float = 1e-4,
                  topdrive: dict | None = None) -> DistributedModel:
    """Steady state of Appendix C.1 (C.1-C.12) plus an axial velocity perturbation dV_b.

    dV_b [m/s] is added to the BHA's velocities (V_b and V_L): chosen small (1e-4 m/s,
    ~1.4% of the nominal V_0) so that an unstable steady state leaves along its own modes.
    ``topdrive``: None (prescribed Omega_0) or TopDrive values (and its input Omega_set)
    over those of :func:`drillcosim.systems.chapter5.rig_defaults`, as the co-simulation's
    ``system_description(..., topdrive=...)`` takes them.
    """
    if system.bitrock.doc_model != "transport":
        raise ParameterError(f"BitRockParams.doc_model = {system.bitrock.doc_model!r}: the "
                             f"distributed model uses 'transport' (5.13)")
    ss = steady_state(system.pipe, system.bha, system.bitrock, system.rig)
    H_0, T_0, cos_L = pipe_start(system, ss)
    I_L = math.acos(min(1.0, cos_L))
    if I_L > INCLINATION_TOL:   # the master's convention check, for the loop's BhaAst
        raise ParameterError(f"DrillPipeParams.survey ends at inclination {I_L!r} rad: the "
                             f"monolithic loop has the vertical chapter-5 BHA (5.18), so the "
                             f"path must end vertical (within {INCLINATION_TOL} rad)")
    pipe = PipeStepper.from_steady_state(system.pipe, ss.V_0, H_0, ss.Omega_0, T_0)
    bitrock = BitRockStepper(system.bitrock, ss.V_0, ss.Omega_0)
    state = ss.bha_state()
    state["V_b"] += dV_b
    state["V_L"] += dV_b
    bha = BHAStepper(system.bha, **state)
    arrays, td = loop_topdrive(rig_defaults(system, ss)[0], topdrive, pipe.grid.dt)
    if td is None:
        return DistributedModel(system, ss, pipe, bitrock, bha, H_0=H_0)
    return DistributedModel(system, ss, pipe, bitrock, bha, td, float(arrays.u[1]), H_0)


@njit(cache=True)
def _record(out, row, c, q, u, lam, n_iter, y, law, pipe):
    """Row ``row`` of the record: the BHA's outputs (:func:`moreau.bha_outputs`, written into
    the work array y), the bit-rock law's (d, W_c, T_c, W_f_max, f_ratio, layer) and the
    pipe's (W_L, T_L, T_0, V_0), in the order of COLUMNS."""
    bha_outputs(c, q, u, lam, 0, n_iter, y)
    for j in range(_NBHA):
        out[row, j] = y[j]
    out[row, _NBHA], out[row, _NBHA + 1], out[row, _NBHA + 2] = law[0], law[1], law[2]
    out[row, _NBHA + 3], out[row, _NBHA + 4], out[row, _NBHA + 5] = law[3], law[4], law[5]
    for j in range(4):
        out[row, _NBHA + 6 + j] = pipe[j]


@njit(cache=True)
def _run(n_steps, every, k0, rig, pipe, dev_a, dev_t, law, bha, out, td):
    """The loop of the module doc over steps k0 .. k0 + n_steps - 1 (a chunk of the run; row
    0 is recorded when k0 = 0), on the packs that :func:`_packs` builds once per run:

    - rig = (dt, H_0, Omega_0): the step and the rig's inputs;
    - pipe = (alpha_a, beta_a, alpha_t, beta_t, pc, last): the invariants and constants
      as kernels.pipe_update takes them and ``last``, the pipe's (W_L, T_L, T_0, V_0)
      between chunks; dev_a, dev_t its deviated-well records, or None for a vertical pipe
      (pipe_step; arguments of their own, so that numba drops pipe_update's deviated
      branch when it compiles the loop: it does so only on a function's own arguments);
    - law = (upsilon, rows, c, tab): the cut surface and the interface law's formation
      rows, bit constants and profile table (:func:`~drillcosim.fmus.bitrock.stepper.interface_law`);
    - bha = (c, K, S, f): the constants, matrices and state of
      :func:`drillcosim.fmus.bha_ast.moreau.bha_step` and its input vector f;
    - td = (s, u, c, y, out): the top drive's state, inputs (T_0, Omega_set), constants and
      outputs as kernels.topdrive_steps takes them, and their record; empty c: no top
      drive, Omega_0 the prescribed speed.

    The packs are unpacked once per call, outside the loop, the constant arrays of the
    pipe, the bit and the BHA into tuples (:mod:`drillcosim.fmus.common.registers`).
    Returns (status, steps done in the run, bounce steps, backward steps)."""
    dt, H_0, Omega_0 = rig
    alpha_a, beta_a, alpha_t, beta_t, pipe_c, last = pipe
    upsilon, rows, bit_c, tab = law
    bha_c, K, S, f = bha
    pc = frozen(pipe_c, N_PIPE)
    c_bit = frozen(bit_c, N_BIT)
    c = frozen(bha_c, N_BHA_C)
    td_s, td_u, td_c, td_y, td_out = td
    n = c_bit[BIT_N]
    topdrive = td_c.shape[0] > 0
    Minv, G = K[0], K[2]     # no stabilizer in chapter 5: Wc and the work arrays unused
    q, u, lam = S[0], S[1], S[2]
    i_b = q.shape[0] - 2     # index of U_b, V_b (BM 0, AST 1)
    y = np.empty(N_OUTPUTS)  # the BHA's outputs of a recorded row
    n_theta = upsilon.shape[0] - 1
    W_L, T_L, T_0, V_0 = last[0], last[1], last[2], last[3]
    if k0 == 0:
        d = n * upsilon[n_theta]
        W_c, T_c, W_f_max, f_ratio, layer, _ = interface_law(q[i_b], d, rows, c_bit, tab)
        _record(out, 0, c, q, u, lam, 0, y, (d, W_c, T_c, W_f_max, f_ratio, layer),
                (W_L, T_L, T_0, V_0))
        if topdrive:
            td_out[0, :] = td_y
    bounce = 0
    backward = 0
    for k in range(k0, k0 + n_steps):
        if topdrive:
            td_u[0] = T_0
            topdrive_steps(1, dt, td_s, td_u, td_c, td_y)
            Omega_0 = td_y[0]
        V_L = u[0]
        Omega_L = interface_omega(c, u)
        W_L, T_L, T_0, V_0 = pipe_update(alpha_a, beta_a, alpha_t, beta_t, V_L, Omega_L, H_0,
                                         Omega_0, pc, dev_a, dev_t)
        if not (math.isfinite(W_L) and math.isfinite(T_L)):
            return 4, k, bounce, backward
        sub = transport_step(upsilon, u[i_b], u[i_b + 1], dt, n)
        if sub < 0:
            return (5 if sub == -2 else 3), k, bounce, backward
        d = n * upsilon[n_theta]
        bounce += in_bounce(d)
        W_c, T_c, W_f_max, f_ratio, layer, _ = interface_law(q[i_b], d, rows, c_bit, tab)
        f[0], f[1], f[2], f[3], f[4], f[5] = W_L, T_L, W_c, T_c, W_f_max, f_ratio
        n_iter, ok = wearflat_step(dt, c, Minv, G, f, q, u, lam)   # no stabilizer in ch. 5
        if not ok:
            return 1, k, bounce, backward
        if not (math.isfinite(u[0]) and math.isfinite(u[1]) and math.isfinite(u[-1])):
            return 2, k, bounce, backward
        backward += u[i_b + 1] < 0.0
        if (k + 1) % every == 0:
            _record(out, (k + 1) // every, c, q, u, lam, n_iter, y,
                    (d, W_c, T_c, W_f_max, f_ratio, layer), (W_L, T_L, T_0, V_0))
            if topdrive:
                td_out[(k + 1) // every, :] = td_y
    last[0], last[1], last[2], last[3] = W_L, T_L, T_0, V_0
    return 0, k0 + n_steps, bounce, backward


def _topdrive_arrays(model: DistributedModel, rows: int):
    """The top drive's arrays for :func:`_run`: state s and outputs y of its stepper (they
    advance in place), inputs (T_0, Omega_set), constants and the record of y; empty ones
    without a top drive."""
    td = model.topdrive
    if td is None:
        empty = np.zeros(0)
        return empty, empty, empty, empty, np.zeros((0, 3))
    return td.s, np.array([np.nan, model.Omega_set]), td.c, td.y, np.full((rows, 3), np.nan)


def _packs(model: DistributedModel, rows: int):
    """The packs rig, pipe, (dev_a, dev_t), law, bha and td of :func:`_run` (its
    docstring), built once per run on the steppers' arrays (which advance in place), with
    ``rows`` recorded rows."""
    pipe, br, bha = model.pipe, model.bitrock, model.bha
    dt = model.dt
    last = np.array([pipe.W_L, pipe.T_L, pipe.T_0, pipe.V_0])
    # a vertical pipe as None: pipe_update then compiles without the deviated step
    dev = (pipe.dev_a, pipe.dev_t) if pipe.dev_a.shape[0] > 0 else (None, None)
    return ((dt, model.H_0, model.system.rig.Omega_0),
            (pipe.alpha_a, pipe.beta_a, pipe.alpha_t, pipe.beta_t, pipe.constants(dt), last),
            dev,
            (br.cut.upsilon, br.formation, br.c, br.table),
            (bha.c, bha.K, bha.bind(dt), np.zeros(6)),
            _topdrive_arrays(model, rows))


def simulate(model: DistributedModel, t_end: float, dt_out: float | None = None) -> RunResult:
    """Run the monolithic loop from the model's state to t_end, recording every dt_out.

    The steppers' arrays (pipe invariants, cut surface, BHA state) are the loop's state and
    advance in place; their time counters and output vectors do not.  A failed step stops
    the run: the result has status "failed", a message naming the component, the time and
    the cause, and the rows recorded up to the failure.  SIGINT / SIGTERM end the run after
    the current chunk of CHUNK_STEPS steps with status "interrupted" and the rows so far.
    """
    pipe, bha, sysp = model.pipe, model.bha, model.system
    dt = model.dt
    n_steps = whole_steps("t_end", t_end, dt)
    every = 1 if dt_out is None else whole_steps("dt_out", dt_out, dt)
    out = np.full((n_steps // every + 1, _NCOL), np.nan)
    g, bp = pipe.grid, bha.params
    rig, pipe_pack, dev, law, bha_pack, td = _packs(model, out.shape[0])
    td_out = td[4]
    status, done, bounce, backward, stop = 0, 0, 0, 0, []
    t0 = _time.perf_counter()
    with interruptible(stop):
        while done < n_steps and status == 0 and not stop:
            status, done, chunk_bounce, chunk_backward = _run(
                min(CHUNK_STEPS, n_steps - done), every, done, rig, pipe_pack, *dev, law,
                bha_pack, out, td)
            bounce += chunk_bounce
            backward += chunk_backward
    wall = _time.perf_counter() - t0
    rows = done // every + 1
    time = np.arange(rows) * (every * dt)
    values = {name: out[:rows, j].copy() for j, name in enumerate(COLUMNS)}
    if model.topdrive is not None:
        values.update({name: td_out[:rows, j].copy() for j, name in enumerate(TOPDRIVE_COLUMNS)})
    meta = dict(solver="monolithic", model=bp.model, dt=dt, dt_out=every * dt, t_end=t_end,
                N_a=g.N_a, N_t=g.N_t, C_a=g.C_a, C_t=g.C_t, n_theta=sysp.bitrock.n_theta,
                bounce_steps=int(bounce), backward_steps=int(backward), steps=int(done))
    if status == 0 and not stop:
        return RunResult(time, values, metadata=meta, timing=dict(total=wall))
    if status == 0:
        return RunResult(time, values, status="interrupted", metadata=meta, timing=dict(total=wall),
                         message=f"interrupted by {stop[0]} at t = {done * dt:.6g} s; results "
                                 f"kept up to t = {time[-1]:.6g} s")
    component, cause = _STATUS[status]
    t_fail = (done + 1) * dt
    state = ", ".join(f"{k} = {v!r}" for k, v in zip(("U", "V"), (bha.q.tolist(), bha.u.tolist())))
    message = (f"{component} at t = {t_fail:.6g} s: {cause}; BHA state {state}; "
               f"results kept up to t = {time[-1]:.6g} s")
    return RunResult(time, values, status="failed", message=message, metadata=meta,
                     timing=dict(total=wall))

"""The co-simulation master: FMI 2.0 co-simulation FMUs driven through fmpy.

Initialization (the same for both algorithms, and the same as libcosim's fixed-step
algorithm, see drillcosim.cosim.libcosim):

1. instantiate every component (logging on, messages captured per component),
   setupExperiment(t0, t_end), set its parameters / input start values by name;
2. enterInitializationMode for all; transfer every connection once (outputs read in
   initialization mode give their start values);
3. exitInitializationMode for all in the Gauss-Seidel order, then read every output:
   the record at t_0 and the coupling values of the first macro step.

Macro step k, from t_k = t0 + k h (integer counter, never summed) to t_{k+1}:

- Gauss-Seidel: for each component in ``order``: set its inputs from the latest
  values, doStep(t_k, h), read its outputs.  A component sees the new outputs of
  the components before it and the t_k outputs of those after it; with order
  pipe -> bitrock -> bha this is Algorithm 5.1.
- Jacobi: set every component's inputs from the t_k values, doStep all, then read
  all outputs.

Sub-stepping inside h is each component's own business (its own parameter).  The
selected outputs are recorded at every t_k, in chunks (:class:`drillcosim.cosim.records.Recorder`:
streamed to the output folder when one is given, so memory does not grow with the run).

A run ends with a status: "ok"; "failed" when a doStep (or get/set) returns
fmi2Discard, fmi2Error or fmi2Fatal, or the record cannot be written (message naming
the component, the call, t_k and the component's own log message); "out_of_bounds" when
an output leaves its bound (``limits`` of the system, e.g. the bit-rock depth of cut: a
diverging coupling, Jacobi or Gauss-Seidel at too large a macro step, grows it without
bound, and so does a model far outside its range); or
"interrupted" by SIGINT / SIGTERM (caught between macro steps).  Every end keeps the rows
t_0 .. t_k completed so far.  After fmi2Fatal nothing more is called on that instance
(FMI 2.0 sec. 2.1.3); after fmi2Error it is only freed; the others are terminated and
freed.

Validity, as the monolithic solvers count it: ``bounce_steps`` are macro steps ending
with the bit in bounce (a BitRock's d, :func:`drillcosim.fmus.bitrock.stepper.in_bounce`),
``backward_steps`` macro steps ending with a BHA's Omega_b < 0.  At macro step = PDE step
these are the monolithic solver's step counts; at a larger macro step they sample the
communication points only (the BitRock's own ``bounce_steps`` output counts its
internal steps).  Validity is :func:`drillcosim.cosim.records.run_validity`, the rule the
monolithic solvers and the studies share: a completed run is valid unless a step turned
backwards; bit bounce is a modelled regime, counted (and its share given in the verdict,
:attr:`drillcosim.cosim.records.RunResult.verdict`), not a reason to drop the run.

``result.timing`` splits the loop's time per component into doStep, get and set
calls (seconds).  In the loop the FMI functions are called through ctypes without
fmpy's wrapper, argument conversion or GIL release (:func:`_hot_function`).

Python FMUs run in the host's interpreter.  When numba's JIT is first set up inside a
pythonfmu call, the process heap can get corrupted (glibc aborts at exit, with fmpy's
simulate_fmu as with this master); compiling one small function in the host before the
FMUs are loaded prevents it.  :func:`init_numba_in_host` does that; the masters here
call it, and any other Python host of these FMUs should.
"""
from __future__ import annotations

import collections
import ctypes
import functools
import shutil
import time as _time
from pathlib import Path

import numpy as np

from drillcosim.cosim.interrupts import interruptible
from drillcosim.cosim.records import CHUNK_ROWS, RecordError, Recorder, RunResult
from drillcosim.cosim.system import System, load_system, project_slave

_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
_c_double = ctypes.c_double
_FMI2_TRUE = ctypes.c_int(1)   # fmi2DoStep: noSetFMUStatePriorToCurrentPoint
LOG_KEEP = 1000
"""Log messages kept per instance (the latest); chosen: a failure's own messages are the
last few, and a component logging every step must not grow the host's memory."""
_BOUNCE = {"BitRock": "d"}                         # model identifier -> bounce signal
_BACKWARD = {"BhaAst": "Omega_b", "BhaLumped": "Omega_b"}   # -> bit rotation signal


@functools.cache
def init_numba_in_host() -> None:
    """Compile (once per process) a small numba function in the host, outside any FMU
    call, so that numba's JIT is set up there.  Setting up only the CPU target context
    is not enough (2 aborts in 100 runs)."""
    import numba

    numba.njit(lambda x: x[0] + 1.0)(np.zeros(1))


class CosimError(RuntimeError):
    """The system could not be set up or initialized; the message names the component."""


class _CallFailed(Exception):
    """A hot FMI call of ``inst`` returned fmi2Discard or worse."""

    def __init__(self, inst, call: str, status: int):
        super().__init__(call, status)
        self.inst, self.call, self.status = inst, call, status


def check_interface(name: str, fmu, md) -> None:
    """Refuse a project FMU built from another version of its slave than the host imports.

    Each FMU runs its own carried copy of the components (drillcosim.cosim.build), but the
    master checks the system's parameters with the host's class of the same component
    (drillcosim.cosim.system) and the user reads the host's documentation of it: an FMU
    whose modelDescription was generated from a different variable list is stale.  The
    build's variables are compared with the class's here.
    """
    cls = project_slave(Path(fmu))
    if cls is None:
        return
    ours = [(v.name, v.fmi_type, v.causality) for v in cls.variables]
    theirs = [(v.name, v.type, v.causality) for v in
              sorted(md.modelVariables, key=lambda v: v.valueReference)]
    if ours != theirs:
        diff = next(f"{a} != {b}" for a, b in zip(ours + [None] * len(theirs),
                                                   theirs + [None] * len(ours)) if a != b)
        raise CosimError(f"component {name!r}: {fmu} was built from another version of "
                         f"{cls.__module__} than this process imports (first difference: "
                         f"{diff}); rebuild it with `drillcosim fmus build`")


def _hot_function(lib: ctypes.PyDLL, name: str):
    """The FMU's C function ``name`` for the stepping loop, from ``lib``, a ``ctypes.PyDLL``
    view of the library fmpy loaded (calls keep the GIL: a Python FMU takes it back on
    every call, so releasing it in between only costs time; the master is single-threaded).
    Called with ctypes objects of the exact C types: ``argtypes`` is not set, so there is
    no argument conversion.  Returns the fmi2Status as an int (the callers test
    ``status > 1`` inline and raise :class:`_CallFailed`)."""
    f = getattr(lib, name)
    f.restype = ctypes.c_int
    return f


class _Group:
    """One typed get or set: value references, a C value array, and slots in the master's
    value vector, all prebuilt, so that a macro step allocates nothing.  A Real get whose
    slots are one block of the value vector writes into it directly (``direct``); the
    other gets and the sets copy value by value between memoryviews of the C array and
    the vector (``pairs``: for the few values of a port, cheaper than numpy's indexing
    by an index array, which also allocates its result).  An Integer or Boolean set takes
    int() of its values (whole numbers: they come from Integer or Boolean outputs or the
    system file)."""

    def __init__(self, lib, name: str, fmi_type: str, vrs: list[int], slots: list[int],
                 vector: np.ndarray):
        from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real, fmi2ValueReference

        self.name = name   # fmi2Get<type> / fmi2Set<type>
        self.call = _hot_function(lib, name)
        self.vrs = (fmi2ValueReference * len(vrs))(*vrs)
        self.n = ctypes.c_size_t(len(vrs))
        ctype = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean}[fmi_type]
        block = list(range(slots[0], slots[0] + len(slots)))
        self.direct = name == "fmi2GetReal" and slots == block
        if self.direct:
            self.values = (ctype * len(vrs)).from_buffer(vector, slots[0] * vector.itemsize)
        else:
            self.values = (ctype * len(vrs))()
        self.real = fmi_type == "Real"
        self.pairs = tuple(enumerate(slots))   # (index in the C array, slot)
        # numpy's view of the C array, whose buffer format a memoryview can index (ctypes'
        # own, "<d", it cannot)
        self.items = memoryview(np.frombuffer(self.values, dtype=np.dtype(ctype)))
        self.vector = memoryview(vector)


class _Instance:
    """One FMU instance with its ports, captured log and timing."""

    def __init__(self, name: str, md, unzip_dir: str):
        from fmpy.fmi2 import FMU2Slave

        self.name = name
        self.variables = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip_dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self._lib = ctypes.PyDLL(self.fmu.dll._name, handle=self.fmu.dll._handle)
        self.log: collections.deque = collections.deque(maxlen=LOG_KEEP)   # (index, status, text)
        self.n_logged = 0
        self.gets: list[_Group] = []
        self.sets: list[_Group] = []
        self.state = "loaded"   # loaded -> instantiated -> ... ; "error"/"fatal" after a failure
        self.t_step = self.t_get = self.t_set = 0.0

    def instantiate(self):
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
        from fmpy.fmi1 import calloc, free

        # The message is a printf format.  fmpy's formatting proxy (fmpy.logging) keeps
        # one logger for the whole process, which would send every instance's messages
        # to the last one registered, so it is not used: pythonfmu passes no arguments,
        # its messages only need '%%' turned back into '%'.
        def logger(env, instance, status, category, message):
            self.log.append((self.n_logged, status,
                             message.decode("utf-8", "replace").replace("%%", "%")))
            self.n_logged += 1

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks = callbacks   # keep the C callbacks alive as long as the instance
        try:
            self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        except Exception:
            raise CosimError(f"component {self.name!r} failed in fmi2Instantiate: "
                             f"{self.messages(0)}") from None
        self.state = "instantiated"
        self._do_step = _hot_function(self._lib, "fmi2DoStep")
        self._c = ctypes.c_void_p(self.fmu.component)   # the hot calls' first argument

    def set_start_values(self, values: dict):
        by_type: dict[str, tuple[list, list]] = {}
        for name, value in values.items():
            v = self.variables[name]
            vrs, vals = by_type.setdefault(v.type, ([], []))
            vrs.append(v.valueReference)
            vals.append(value)
        setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
                  "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}
        for fmi_type, (vrs, vals) in by_type.items():
            setter[fmi_type](vrs, vals)

    def add_groups(self, kind: str, refs: list[tuple[str, int]], vector: np.ndarray):
        """Typed port groups from (variable name, slot) pairs of the master's value vector;
        kind "get" or "set"."""
        by_type: dict[str, tuple[list, list]] = {}
        for name, slot in refs:
            v = self.variables[name]
            vrs, slots = by_type.setdefault(v.type, ([], []))
            vrs.append(v.valueReference)
            slots.append(slot)
        verb = "Get" if kind == "get" else "Set"
        groups = [_Group(self._lib, f"fmi2{verb}{t}", t, vrs, slots, vector)
                  for t, (vrs, slots) in by_type.items()]
        (self.gets if kind == "get" else self.sets).extend(groups)

    def get(self):
        """Read the outputs into the master's value vector (their slots)."""
        t = _time.perf_counter()
        c = self._c
        for g in self.gets:
            status = g.call(c, g.vrs, g.n, g.values)
            if status > 1:
                raise _CallFailed(self, g.name, status)
            if not g.direct:
                items, vector = g.items, g.vector
                for i, slot in g.pairs:
                    vector[slot] = items[i]
        self.t_get += _time.perf_counter() - t

    def set(self):
        """Set the inputs from the master's value vector (the slots of their sources)."""
        t = _time.perf_counter()
        c = self._c
        for g in self.sets:
            items, vector = g.items, g.vector
            if g.real:
                for i, slot in g.pairs:
                    items[i] = vector[slot]
            else:
                for i, slot in g.pairs:
                    items[i] = int(vector[slot])
            status = g.call(c, g.vrs, g.n, g.values)
            if status > 1:
                raise _CallFailed(self, g.name, status)
        self.t_set += _time.perf_counter() - t

    def do_step(self, t: ctypes.c_double, h: ctypes.c_double):
        """fmi2DoStep from t over h (C doubles the loop keeps, so that a step builds none)."""
        t0 = _time.perf_counter()
        status = self._do_step(self._c, t, h, _FMI2_TRUE)
        if status > 1:
            raise _CallFailed(self, "fmi2DoStep", status)
        self.t_step += _time.perf_counter() - t0

    def messages(self, since: int) -> str:
        """The log messages of status discard or worse from index ``since`` on (a run stops
        at the first failure, so in the stepping loop these are the failure's own)."""
        text = [m for i, s, m in self.log if i >= since and s >= 2]
        return " | ".join(text) if text else "(no log message from the component)"

    def close(self):
        """Terminate and free, as far as the FMI state machine allows."""
        if self.state in ("loaded", "fatal"):
            return
        if self.state != "error":
            try:
                self.fmu.terminate()
            except Exception:
                pass   # a component that cannot terminate is freed all the same
        self.fmu.freeInstance()
        self.state = "freed"


class _Run:
    """One run of a system: its instances, the master's value vector and the checks."""

    def __init__(self, system: System):
        self.system = system
        self.instances: dict[str, _Instance] = {}
        self.unzip_dirs: dict[Path, str] = {}
        self.stop_signal: list[str] = []   # names of SIGINT / SIGTERM received
        self.bounce = self.backward = 0

    def load(self) -> None:
        """Extract each FMU once, refuse stale project FMUs, create the instances."""
        from fmpy import extract, read_model_description

        for comp in self.system.components:
            if comp.fmu not in self.unzip_dirs:
                self.unzip_dirs[comp.fmu] = extract(str(comp.fmu))
            md = read_model_description(str(comp.fmu))
            check_interface(comp.name, comp.fmu, md)
            self.instances[comp.name] = _Instance(comp.name, md, self.unzip_dirs[comp.fmu])

    def wire(self) -> tuple[dict[str, str], int]:
        """Slots of the value vector (one block per component, its Real outputs first, read
        in place; then the time), the port groups and what the record gathers; returns the
        record's columns (name -> FMI type) and the number of watched signals gathered after
        them (validity counters, not stored)."""
        s = self.system
        bounce = [(c.name, _BOUNCE[c.model]) for c in s.components if c.model in _BOUNCE]
        backward = [(c.name, _BACKWARD[c.model]) for c in s.components if c.model in _BACKWARD]
        watched = bounce + backward
        refs = [c.source for c in s.connections] + list(s.outputs) + watched
        refs += [x.ref for x in s.limits]
        slot: dict[tuple[str, str], int] = {}
        for name, inst in self.instances.items():
            mine = [ref for ref in refs if ref[0] == name]
            for ref in sorted(mine, key=lambda r: inst.variables[r[1]].type != "Real"):
                slot.setdefault(ref, len(slot))
        self.time_slot = len(slot)
        self.values = np.zeros(len(slot) + 1)
        for name, inst in self.instances.items():
            inst.add_groups("get", [(var, i) for (comp, var), i in slot.items() if comp == name],
                            self.values)
            inst.add_groups("set", [(c.target[1], slot[c.source])
                                    for c in s.connections if c.target[0] == name], self.values)
        columns = {"time": "Real"}
        columns.update({".".join(o): self.instances[o[0]].variables[o[1]].type for o in s.outputs})
        extra = [ref for ref in watched if ref not in s.outputs]
        gathered = list(s.outputs) + extra
        self.gather = np.array([self.time_slot] + [slot[r] for r in gathered], dtype=np.intp)
        self.bounce_cols = [1 + gathered.index(ref) for ref in bounce]
        self.backward_cols = [1 + gathered.index(ref) for ref in backward]
        self.bounds = [(slot[x.ref], x.lo, x.hi, x) for x in s.limits]
        self.ordered = [self.instances[name] for name in s.order]
        return columns, len(extra)

    def count(self, block: np.ndarray, first_row: int) -> None:
        """Add a chunk's bounce and backward rows to the counters (row 0, the initial
        state, is no step)."""
        from drillcosim.fmus.bitrock.stepper import in_bounce

        steps = block[1:] if first_row == 0 else block
        for j in self.bounce_cols:
            self.bounce += int(np.count_nonzero(in_bounce(np.ascontiguousarray(steps[:, j]))))
        for j in self.backward_cols:
            self.backward += int(np.count_nonzero(steps[:, j] < 0.0))

    def _call(self, inst: _Instance, what: str, fn, *args):
        """An initialization call; a failure raises CosimError with the component's log."""
        from fmpy.fmi1 import FMICallException

        mark = inst.n_logged
        try:
            return fn(*args)
        except (FMICallException, _CallFailed) as exc:
            inst.state = {3: "error", 4: "fatal"}.get(exc.status, inst.state)
            raise CosimError(f"component {inst.name!r} failed in {what} with fmi2"
                             f"{_STATUS[exc.status].capitalize()}: {inst.messages(mark)}") from None

    def initialize(self) -> None:
        """Steps 1-3 of the module doc; the values hold the outputs at t_0 afterwards."""
        s, values = self.system, self.values
        for comp in s.components:
            inst = self.instances[comp.name]
            self._call(inst, "fmi2Instantiate", inst.instantiate)
            self._call(inst, "fmi2SetupExperiment", inst.fmu.setupExperiment, None,
                       s.start_time, s.start_time + s.n_steps * s.macro_step)
            self._call(inst, "setting parameters", inst.set_start_values, comp.parameters)
        for what, fn in (("fmi2EnterInitializationMode", lambda i: i.fmu.enterInitializationMode()),
                         ("fmi2Get (initialization mode)", lambda i: i.get()),
                         ("fmi2Set (initialization mode)", lambda i: i.set()),
                         ("fmi2ExitInitializationMode", lambda i: i.fmu.exitInitializationMode()),
                         ("fmi2Get", lambda i: i.get())):
            for inst in self.ordered:
                self._call(inst, what, fn, inst)
        for inst in self.ordered:
            inst.t_get = inst.t_set = 0.0
        values[self.time_slot] = s.start_time

    def step_loop(self, recorder: Recorder, bar) -> tuple[str, str]:
        """Macro steps until the end, a failure, a bound or a signal: (status, message)."""
        s, values, gather = self.system, self.values, self.gather
        h, t0 = s.macro_step, s.start_time
        ordered, bounds, time_slot = self.ordered, self.bounds, self.time_slot
        gauss_seidel = s.algorithm == "gauss-seidel"
        take, next_row, commit = values.take, recorder.next_row, recorder.commit
        t_c, h_c = _c_double(), _c_double(h)   # doStep's arguments
        take(gather, out=next_row())
        commit()
        for k in range(s.n_steps):
            if self.stop_signal:
                return "interrupted", (f"interrupted by {self.stop_signal[0]} before the macro "
                                       f"step from t = {t0 + k * h!r} s")
            t = t0 + k * h
            t_c.value = t
            try:
                if gauss_seidel:
                    for inst in ordered:
                        inst.set()
                        inst.do_step(t_c, h_c)
                        inst.get()
                else:
                    for inst in ordered:
                        inst.set()
                    for inst in ordered:
                        inst.do_step(t_c, h_c)
                    for inst in ordered:
                        inst.get()
            except _CallFailed as exc:
                return "failed", self._failure(exc, t, k)
            values[time_slot] = t0 + (k + 1) * h
            take(gather, out=next_row())
            commit()
            for i, lo, hi, limit in bounds:
                if not lo <= values.item(i) <= hi:
                    return "out_of_bounds", _bound_text(limit, values[i], t0 + (k + 1) * h)
            bar.update(1)
        return "ok", ""

    def _failure(self, exc: _CallFailed, t: float, k: int) -> str:
        inst = exc.inst
        inst.state = {3: "error", 4: "fatal"}.get(exc.status, inst.state)
        call = exc.call
        if call == "fmi2DoStep":
            call = f"fmi2DoStep from t = {t!r} s (macro step {k}, h = {self.system.macro_step!r} s)"
        return (f"component {inst.name!r} failed in {call} with fmi2"
                f"{_STATUS[exc.status].capitalize()}: {inst.messages(0)}")

    def timing(self, wall: float) -> dict:
        timing = {i.name: dict(do_step=i.t_step, get=i.t_get, set=i.t_set) for i in self.ordered}
        timing["total"] = wall
        return timing

    def close(self) -> None:
        for inst in self.instances.values():
            inst.close()
        for d in self.unzip_dirs.values():
            shutil.rmtree(d, ignore_errors=True)


def _bound_text(limit, value: float, t: float) -> str:
    comp, var = limit.ref
    return (f"component {comp!r}: output {var} = {float(value)!r} at t = {t!r} s is outside its bound "
            f"[{limit.lo!r}, {limit.hi!r}] ({limit.why}); rows kept up to t = {t!r} s")


def simulate(system: System | str | Path, progress: bool = False, out_dir=None,
             chunk_rows: int = CHUNK_ROWS) -> RunResult:
    """Run a system (a :class:`System` or a system file) and return its record.

    With ``out_dir`` the record streams there chunk by chunk (memory bounded by a chunk;
    the result then holds no arrays, :func:`drillcosim.cosim.records.read_results` reads
    them); without, it is kept in memory.  The run's end is its status (module doc);
    setup and initialization failures raise :class:`CosimError`, an unwritable folder
    :class:`drillcosim.cosim.records.RecordError`.
    """
    if not isinstance(system, System):
        system = load_system(system)
    init_numba_in_host()
    run = _Run(system)
    try:
        run.load()
        columns, hidden = run.wire()
        recorder = Recorder(columns, out_dir, chunk_rows, on_flush=run.count, hidden=hidden)
        with interruptible(run.stop_signal):
            try:
                run.initialize()
            except CosimError as exc:
                recorder.close(dict(system=system.describe(), status="failed", message=str(exc),
                                    rows=0, timing={}))
                raise
            status, message, wall = _steps(run, recorder, progress)
    finally:
        run.close()
    return _finish(run, recorder, status, message, wall)


def _steps(run: _Run, recorder: Recorder, progress: bool) -> tuple[str, str, float]:
    """The macro steps with a progress bar, then the last chunk flushed: (status, message,
    wall time of the loop)."""
    from tqdm import tqdm

    system = run.system
    wall = _time.perf_counter()
    with tqdm(total=system.n_steps, unit="step", disable=not progress,
              desc=Path(system.source).name) as bar:
        try:
            status, message = run.step_loop(recorder, bar)
        except KeyboardInterrupt:
            status, message = "interrupted", "interrupted by a second SIGINT"
        except RecordError as exc:
            status, message = "failed", str(exc)
    wall = _time.perf_counter() - wall
    try:
        recorder.flush()
    except RecordError as exc:
        status, message = "failed", str(exc)
    return status, message, wall


def _finish(run: _Run, recorder: Recorder, status: str, message: str, wall: float) -> RunResult:
    """Close the record with the run's metadata and return the result."""
    meta = dict(system=run.system.describe(), bounce_steps=run.bounce,
                backward_steps=run.backward, rows=recorder.rows)
    timing = run.timing(wall)
    result = RunResult(np.zeros(0), {}, status, message, meta, timing, path=recorder.out)
    try:
        recorder.close(result.meta())
    except RecordError as exc:
        result.status, result.message = "failed", f"{message}; {exc}".lstrip("; ")
    if recorder.out is None:
        columns = recorder.columns()
        result.time = columns.pop("time")
        result.values = columns
    return result


def format_timing(timing: dict) -> str:
    """A small table of the per-component time split (for benchmarks)."""
    lines = [f"{'component':<12} {'doStep [s]':>11} {'get [s]':>9} {'set [s]':>9} {'FMI share':>9}"]
    for name, t in timing.items():
        if name == "total":
            continue
        fmi = t["get"] + t["set"]
        share = fmi / (fmi + t["do_step"]) if fmi + t["do_step"] > 0 else 0.0
        lines.append(f"{name:<12} {t['do_step']:11.4f} {t['get']:9.4f} {t['set']:9.4f} {share:9.1%}")
    lines.append(f"{'total':<12} {timing.get('total', 0.0):11.4f}")
    return "\n".join(lines)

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
selected outputs are recorded at every t_k.  A doStep (or get/set) that returns
fmi2Discard, fmi2Error or fmi2Fatal stops the run: the result keeps the rows
t_0 .. t_k completed so far, ``status = "failed"`` and a message naming the
component, the call, t_k and the component's own log message.  After fmi2Fatal
nothing more is called on that instance (FMI 2.0 sec. 2.1.3); after fmi2Error it is
only freed; the others are terminated and freed.

``result.timing`` splits the loop's time per component into doStep, get and set
calls (seconds), so the FMI overhead can be compared with the stepping itself.  In the
loop the FMI functions are called through ctypes without fmpy's wrapper, argument
conversion or GIL release (:func:`_hot_function`); everything else goes through fmpy.

Python FMUs run in the host's interpreter.  When numba's JIT is first set up inside
a pythonfmu call, the process heap gets corrupted: about one run in twenty then
aborts at exit (glibc "corrupted double-linked list"), with fmpy's simulate_fmu as
with this master.  With one small function compiled by the host before the FMUs are
loaded, none of 150 runs of this master aborted.  :func:`init_numba_in_host` does
that; the masters here call it, and any other Python host of these FMUs should.
"""
from __future__ import annotations

import ctypes
import functools
import shutil
import time as _time
from pathlib import Path

import numpy as np

from drillcosim.cosim.records import RunResult
from drillcosim.cosim.system import System, load_system

_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
_c_double = ctypes.c_double
_FMI2_TRUE = ctypes.c_int(1)   # fmi2DoStep: noSetFMUStatePriorToCurrentPoint


@functools.cache
def init_numba_in_host() -> None:
    """Compile (once per process) a small numba function in the host, outside any FMU
    call, so that numba's JIT is set up there.  Setting up only the CPU target context
    is not enough (2 aborts in 100 runs)."""
    import numba

    numba.njit(lambda x: x[0] + 1.0)(np.zeros(1))


class CosimError(RuntimeError):
    """The system could not be set up or initialized; the message names the component."""


def check_interface(name: str, fmu, md, unzip_dir: str) -> None:
    """Refuse a project FMU built from another version of its slave than the host imports.

    Python FMUs share the host's ``sys.modules``: when the host can import the project's
    ``fmus`` package (as this master does), an FMU's entry module ``from fmus.x.slave
    import Cls`` gets the host's class, not the copy in the FMU's resources.  If the FMU's
    modelDescription was generated from a different variable list, value references would
    point at other variables; the build's variables are compared with the class's here.
    """
    import importlib
    import importlib.util
    import re

    entry = Path(unzip_dir, "resources", "slavemodule.txt")
    if not entry.is_file():
        return
    source = Path(unzip_dir, "resources", entry.read_text().strip() + ".py")
    found = re.search(r"^from (\S+) import (\w+)$", source.read_text() if source.is_file() else "",
                      re.MULTILINE)
    if not found or importlib.util.find_spec(found.group(1).split(".")[0]) is None:
        return
    cls = getattr(importlib.import_module(found.group(1)), found.group(2), None)
    if cls is None or not hasattr(cls, "variables"):
        return
    ours = [(v.name, v.fmi_type, v.causality) for v in cls.variables]
    theirs = [(v.name, v.type, v.causality) for v in
              sorted(md.modelVariables, key=lambda v: v.valueReference)]
    if ours != theirs:
        diff = next(f"{a} != {b}" for a, b in zip(ours + [None] * len(theirs),
                                                   theirs + [None] * len(ours)) if a != b)
        raise CosimError(f"component {name!r}: {fmu} was built from another version of "
                         f"{found.group(1)} than this process imports (first difference: "
                         f"{diff}); rebuild it with `drillcosim fmus build`")


def _hot_function(lib: ctypes.PyDLL, name: str):
    """The FMU's C function ``name`` for the stepping loop, from ``lib``, a ``ctypes.PyDLL``
    view of the library fmpy loaded (calls keep the GIL: a Python FMU takes it back on
    every call, so releasing it in between only costs time; the master is single-threaded).
    Called with ctypes objects of the exact C types: ``argtypes`` is not set, so there is
    no argument conversion.  Returns the fmi2Status as an int (see :func:`_raise`)."""
    f = getattr(lib, name)
    f.restype = ctypes.c_int
    return f


def _raise(name: str, status: int) -> None:
    """Raise fmpy's FMICallException for a hot call that returned a status worse than
    fmi2Warning (the callers test ``status > 1`` inline)."""
    from fmpy.fmi1 import FMICallException

    raise FMICallException(function=name, status=status)


class _Group:
    """One typed get or set: value references, a C value array, and slots in the master's
    value vector (all preallocated, so a macro step allocates nothing).  A Real get whose
    slots are one block of the value vector writes into it directly (``direct``)."""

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
        self.view = np.ctypeslib.as_array(self.values)
        self.slots = np.asarray(slots, dtype=np.intp)


class _Instance:
    """One FMU instance with its ports, captured log and timing."""

    def __init__(self, name: str, md, unzip_dir: str):
        from fmpy.fmi2 import FMU2Slave

        self.name = name
        self.variables = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip_dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self._lib = ctypes.PyDLL(self.fmu.dll._name, handle=self.fmu.dll._handle)
        self.log: list[tuple[int, str]] = []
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
            self.log.append((status, message.decode("utf-8", "replace").replace("%%", "%")))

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

    def get(self, values: np.ndarray):
        t = _time.perf_counter()
        c = self._c
        for g in self.gets:
            status = g.call(c, g.vrs, g.n, g.values)
            if status > 1:
                _raise(g.name, status)
            if not g.direct:
                values[g.slots] = g.view
        self.t_get += _time.perf_counter() - t

    def set(self, values: np.ndarray):
        t = _time.perf_counter()
        c = self._c
        for g in self.sets:
            g.view[:] = values[g.slots]
            status = g.call(c, g.vrs, g.n, g.values)
            if status > 1:
                _raise(g.name, status)
        self.t_set += _time.perf_counter() - t

    def do_step(self, t: float, h: float):
        t0 = _time.perf_counter()
        status = self._do_step(self._c, _c_double(t), _c_double(h), _FMI2_TRUE)
        if status > 1:
            _raise("fmi2DoStep", status)
        self.t_step += _time.perf_counter() - t0

    def messages(self, since: int) -> str:
        """The log messages of status discard or worse from index ``since`` on (a run stops
        at the first failure, so in the stepping loop these are the failure's own)."""
        text = [m for s, m in self.log[since:] if s >= 2]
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


def simulate(system: System | str | Path, progress: bool = False) -> RunResult:
    """Run a system (a :class:`System` or a system file) and return its record.

    A failing component ends the run early with ``status = "failed"``; setup and
    initialization failures raise :class:`CosimError`.
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from tqdm import tqdm

    if not isinstance(system, System):
        system = load_system(system)
    init_numba_in_host()
    h, t0, n = system.macro_step, system.start_time, system.n_steps
    unzip_dirs: dict[Path, str] = {}
    instances: dict[str, _Instance] = {}
    metadata = dict(system=system.describe())
    try:
        for comp in system.components:
            if comp.fmu not in unzip_dirs:
                unzip_dirs[comp.fmu] = extract(str(comp.fmu))
            md = read_model_description(str(comp.fmu))
            check_interface(comp.name, comp.fmu, md, unzip_dirs[comp.fmu])
            instances[comp.name] = _Instance(comp.name, md, unzip_dirs[comp.fmu])

        # Slots of the master's value vector: every connected or recorded output.
        # One block per component, its Real outputs first (read into the block directly).
        refs = [c.source for c in system.connections] + list(system.outputs)
        slot: dict[tuple[str, str], int] = {}
        for name, inst in instances.items():
            mine = [ref for ref in refs if ref[0] == name]
            for ref in sorted(mine, key=lambda r: inst.variables[r[1]].type != "Real"):
                slot.setdefault(ref, len(slot))
        values = np.zeros(len(slot))
        for name, inst in instances.items():
            inst.add_groups("get", [(var, s) for (comp, var), s in slot.items() if comp == name],
                            values)
            inst.add_groups("set", [(c.target[1], slot[c.source])
                                    for c in system.connections if c.target[0] == name], values)
        record_slots = np.array([slot[o] for o in system.outputs], dtype=np.intp)
        record = np.full((n + 1, len(record_slots)), np.nan)
        ordered = [instances[name] for name in system.order]

        def call(inst: _Instance, what: str, fn, *args):
            mark = len(inst.log)
            try:
                return fn(*args)
            except FMICallException as exc:
                inst.state = {3: "error", 4: "fatal"}.get(exc.status, inst.state)
                raise CosimError(f"component {inst.name!r} failed in {what} with fmi2"
                                 f"{_STATUS[exc.status].capitalize()}: {inst.messages(mark)}") from None

        # Initialization.
        for comp in system.components:
            inst = instances[comp.name]
            call(inst, "fmi2Instantiate", inst.instantiate)
            call(inst, "fmi2SetupExperiment", inst.fmu.setupExperiment, None, t0, t0 + n * h)
            call(inst, "setting parameters", inst.set_start_values, comp.parameters)
        for inst in ordered:
            call(inst, "fmi2EnterInitializationMode", inst.fmu.enterInitializationMode)
        for inst in ordered:
            call(inst, "fmi2Get (initialization mode)", inst.get, values)
        for inst in ordered:
            call(inst, "fmi2Set (initialization mode)", inst.set, values)
        for inst in ordered:
            call(inst, "fmi2ExitInitializationMode", inst.fmu.exitInitializationMode)
        for inst in ordered:
            call(inst, "fmi2Get", inst.get, values)
            inst.t_get = inst.t_set = 0.0
        record[0] = values[record_slots]

        # Macro steps.
        status, message, done = "ok", "", n
        gauss_seidel = system.algorithm == "gauss-seidel"
        wall = _time.perf_counter()
        with tqdm(total=n, unit="step", disable=not progress, desc=Path(system.source).name) as bar:
            for k in range(n):
                t = t0 + k * h
                try:   # ``inst`` and ``what`` name the call in progress
                    if gauss_seidel:
                        for inst in ordered:
                            what = "set"
                            inst.set(values)
                            what = "step"
                            inst.do_step(t, h)
                            what = "get"
                            inst.get(values)
                    else:
                        what = "set"
                        for inst in ordered:
                            inst.set(values)
                        what = "step"
                        for inst in ordered:
                            inst.do_step(t, h)
                        what = "get"
                        for inst in ordered:
                            inst.get(values)
                except FMICallException as exc:
                    inst.state = {3: "error", 4: "fatal"}.get(exc.status, inst.state)
                    call_name = {"set": "fmi2SetReal/Integer/Boolean", "get": "fmi2Get",
                                 "step": f"fmi2DoStep from t = {t!r} s (macro step {k}, h = {h!r} s)"}
                    status, done = "failed", k
                    message = (f"component {inst.name!r} failed in {call_name[what]} with fmi2"
                               f"{_STATUS[exc.status].capitalize()}: {inst.messages(0)}")
                    break
                record[k + 1] = values[record_slots]
                bar.update(1)
        timing = {i.name: dict(do_step=i.t_step, get=i.t_get, set=i.t_set) for i in ordered}
        timing["total"] = _time.perf_counter() - wall
    finally:
        for inst in instances.values():
            inst.close()
        for d in unzip_dirs.values():
            shutil.rmtree(d, ignore_errors=True)

    kinds = {o: instances[o[0]].variables[o[1]].type for o in system.outputs}
    dtype = {"Real": float, "Integer": np.int64, "Boolean": bool}
    columns = {".".join(o): record[: done + 1, j].astype(dtype[kinds[o]])
               for j, o in enumerate(system.outputs)}
    times = t0 + np.arange(done + 1) * h
    return RunResult(time=times, values=columns, status=status, message=message,
                     metadata=metadata, timing=timing)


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

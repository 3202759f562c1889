"""FMI 2.0 co-simulation slave plumbing shared by the components (pythonfmu 0.7).

A component's slave derives from :class:`SteppedSlave`, lists its interface as a tuple of
:class:`Var` and builds its stepper (contract: :class:`Stepper`) in ``make_stepper`` on
entering initialization mode, so that the outputs read there are the initial ones;
registration, value exchange and every FMI call's answer are here.

The answers follow the FMI 2.0 co-simulation state machine (sec. 4.2.4).  pythonfmu 0.7
answers a returned call with fmi2OK, ``do_step`` returning False with fmi2Discard and an
exception with fmi2Fatal; it has no fmi2Error.  The project's FMUs carry a C front as
their linux64 binary (drillcosim.cosim.fmi_shim) through which the slave sets the status
of the call in progress (:data:`SHIM_STATUS_FUNCTION`).  A call the standard refuses
(wrong state, wrong variable, off-time step, a saved state that does not fit) is logged
with status fmi2Error, not applied, answered fmi2Error, and puts the instance in the
error state: there only fmi2Get*, the saved-state calls, fmi2Reset and fmi2FreeInstance
are accepted, any other call is refused again (fmi2Error).  Without the front (an FMU
built without a C compiler, or run on win64 / darwin with pythonfmu's own binaries) the
states, refusals and logs are the same, but a refused call is answered fmi2OK (doStep:
fmi2Discard).  Through the front, the exchange of every macro step (fmi2GetReal /
fmi2GetInteger of outputs, fmi2SetReal of finite inputs, in a state that allows it) is
answered by the front itself from the slave's exchange table (:class:`_Exchange`), with
the values the slave's own hot paths (``get_real``, ``set_real``) would give; every
other call reaches the slave.

Saved state (canGetAndSetFMUstate, canSerializeFMUstate): fmi2GetFMUstate saves the
whole instance, the FMI layer (state-machine state, time and its compensation term,
inputs, outputs, parameters, the first refusal) and the component's ``state_fields``
(:mod:`drillcosim.fmus.common.state`); fmi2SetFMUstate restores it, the component's
arrays in place.  The calls are accepted in every state but fmi2Fatal's (FMI 2.0 sec.
4.2.4).  A state restores into an instance of the same FMU and structure; saved after
exitInitializationMode, only into an instance past it with the same (fixed) parameters;
saved before, into any: before it the component is a function of the parameters alone,
so it is not saved, and a state restored into initialization mode rebuilds it from the
restored parameters, as enterInitializationMode does.  Anything else is refused,
naming what differs.  pythonfmu deserializes without the instance, so bytes that cannot
be read are refused when the state is set.
"""
from __future__ import annotations

import _ctypes
import ctypes
import dataclasses
import math
import os
import sys
import weakref
from typing import Any, ClassVar, Mapping, Protocol

import numpy as np

try:   # inside an FMU: the pythonfmu runtime it carries (drillcosim.cosim.build)
    from .._pythonfmu.fmi2slave import Fmi2Slave
    from .._pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
    from .._pythonfmu.variables import Boolean, Integer, Real, String
    from .._pythonfmu.default_experiment import DefaultExperiment
except ModuleNotFoundError as err:   # the source tree: the installed pythonfmu
    if not (err.name or "").endswith("._pythonfmu"):
        raise
    from pythonfmu.fmi2slave import Fmi2Slave
    from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
    from pythonfmu.variables import Boolean, Integer, Real, String
    from pythonfmu.default_experiment import DefaultExperiment

from .state import SavedState, StateFormatError, differences, fingerprint

_FMI_TYPES = {float: Real, int: Integer, bool: Boolean, str: String}
_ANNOTATIONS = {"float": float, "int": int, "bool": bool, "str": str}


@dataclasses.dataclass(frozen=True)
class Var:
    """One scalar FMU variable: name, causality, start value (its Python type gives the
    FMI type: float -> Real, int -> Integer, bool -> Boolean, str -> String), unit and
    description.

    Parameters are ``fixed`` (read once, when the stepper is built); Real inputs and
    outputs are ``continuous``, the other types ``discrete``.  An input is ``required``
    when its start value is no meaningful operating value (a load or a drive that must come
    from another component or from the system file); the build lists the required inputs
    in the FMU's manifest and a system leaving one unset is refused
    (drillcosim.cosim.system).
    """

    name: str
    causality: str
    start: float | int | bool | str
    unit: str = ""
    description: str = ""
    required: bool = False

    def __post_init__(self):
        if self.causality not in ("parameter", "input", "output"):
            raise ValueError(f"Var {self.name!r}: causality = {self.causality!r} is not allowed; "
                             f"choose one of ['input', 'output', 'parameter']")
        if type(self.start) not in _FMI_TYPES:
            raise ValueError(f"Var {self.name!r}: start = {self.start!r} is a "
                             f"{type(self.start).__name__}; use float, int, bool or str")
        if self.causality != "parameter" and isinstance(self.start, str):
            raise ValueError(f"Var {self.name!r}: String variables must be parameters")
        if self.required and self.causality != "input":
            raise ValueError(f"Var {self.name!r}: only inputs can be required")

    @classmethod
    def parameter(cls, name: str, start, unit: str = "", description: str = "") -> "Var":
        return cls(name, "parameter", start, unit, description)

    @classmethod
    def input(cls, name: str, start, unit: str = "", description: str = "",
              required: bool = False) -> "Var":
        return cls(name, "input", start, unit, description, required)

    @classmethod
    def output(cls, name: str, start, unit: str = "", description: str = "") -> "Var":
        return cls(name, "output", start, unit, description)

    @property
    def fmi_type(self) -> str:
        """"Real", "Integer", "Boolean" or "String"."""
        return _FMI_TYPES[type(self.start)].__name__

    @property
    def variability(self) -> str:
        if self.causality == "parameter":
            return "fixed"
        return "continuous" if isinstance(self.start, float) else "discrete"

    @property
    def unit_attr(self) -> str:
        """The FMI unit: empty for dimensionless ("" or "-")."""
        return "" if self.unit in ("", "-") else self.unit


def parameter_vars(params_cls, prefix: str = "", exclude: tuple[str, ...] = ()) -> tuple[Var, ...]:
    """Parameter variables mirroring a Validated parameter dataclass.

    Each scalar field becomes ``Var.parameter(prefix + name, default, unit, source)``; a
    field holding a nested dataclass is flattened with ``name.`` as prefix (structured
    names, e.g. ``bit.a``).  Any other field (tuples of layers, ...) must be listed in
    ``exclude``, so nothing is silently dropped.
    """
    out = []
    for f in dataclasses.fields(params_cls):
        if f.name in exclude:
            continue
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        if dataclasses.is_dataclass(default):
            out.extend(parameter_vars(type(default), f"{prefix}{f.name}."))
            continue
        kind = _ANNOTATIONS.get(f.type if isinstance(f.type, str) else getattr(f.type, "__name__", ""))
        if kind is None or not f.metadata:
            raise ValueError(f"{params_cls.__name__}.{f.name} is not a scalar parameter; "
                             f"pass it in exclude and handle it in the slave")
        meta = f.metadata
        out.append(Var.parameter(prefix + f.name, kind(default), meta["unit"],
                                 f"{meta['doc'] or f.name} (default: {meta['source']})"))
    return tuple(out)


def build_params(params_cls, values: Mapping[str, Any], prefix: str = ""):
    """The dataclass instance from parameter values named as :func:`parameter_vars` names
    them (fields missing from ``values`` keep their defaults); validation runs as usual."""
    kwargs = {}
    for f in dataclasses.fields(params_cls):
        key = prefix + f.name
        default = f.default if f.default is not dataclasses.MISSING else None
        if dataclasses.is_dataclass(default):
            kwargs[f.name] = build_params(type(default), values, f"{key}.")
        elif key in values:
            kwargs[f.name] = values[key]
    return params_cls(**kwargs)


class Stepper(Protocol):
    """What :class:`SteppedSlave` needs from a component's stepper, array-based so that a
    doStep is one Python call into the component's kernels:

    - ``inputs`` / ``outputs``: signal names in the order of the slave's ``variables``
      (checked when the stepper is built);
    - ``step(t, dt, u) -> (ok, message)`` advances from ``t`` to ``t + dt`` with ``u``
      (float64, ``inputs`` order, Integer and Boolean as whole floats, always finite)
      held; ``ok = False`` is a step it could not take; an exception a broken component;
    - ``y``: float64 array of the outputs in ``outputs`` order, kept current from
      construction on and read in place by the slave;
    - ``state_fields``: the component's mutable state besides ``y`` (which the slave
      saves), listed once: ``save() -> dict``, ``restore(dict)`` in place and a JSON-able
      ``structure`` (a :class:`drillcosim.fmus.common.state.StateFields`).  A restored
      component continues bit for bit as the saved one would have.
    """

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    y: np.ndarray
    state_fields: Any

    def step(self, t: float, dt: float, u: np.ndarray) -> tuple[bool, str]: ...


class ComponentError(RuntimeError):
    """A component failed; the message names component, FMI call, time and cause."""


def _step_text(t: float, dt: float) -> str:
    return f"doStep from t = {t!r} s over dt = {dt!r} s"


def _fmi_text(message: str) -> str:
    """pythonfmu passes log messages to the FMI logger as a printf format: escape '%'."""
    return message.replace("%", "%%")


def _non_finite(kind: str, names: tuple[str, ...], values: list[float]) -> str | None:
    """None if every value is finite, else a cause naming the first culprit."""
    # one sum is finite when every term is; only then look for the culprit (a sum of
    # finite terms can also overflow)
    if math.isfinite(sum(values)):
        return None
    bad = next((i for i, v in enumerate(values) if not math.isfinite(v)), None)
    if bad is None:
        return None
    return f"{kind} {names[bad]} = {values[bad]!r} is not finite"


_SOURCES = ("output", "input", "parameter")   # index = the source kind in the get/set tables
_CASTS = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
_PLACEHOLDER = {"Real": math.nan, "Integer": 0, "Boolean": False, "String": ""}

# States of FMI 2.0 sec. 4.2.4 ("step failed": a doStep the stepper refused).
INSTANTIATED, INITIALIZATION, STEPPING, STEP_FAILED = ("instantiated", "initialization mode",
                                                       "step complete", "step failed")
TERMINATED, ERROR, FATAL = "terminated", "error", "fatal"
_STATES = (INSTANTIATED, INITIALIZATION, STEPPING, STEP_FAILED, TERMINATED, ERROR, FATAL)
_GETTABLE = (INITIALIZATION, STEPPING, STEP_FAILED, TERMINATED, ERROR)
_SAVED_STATE_CALLS = _STATES[:-1]   # FMI 2.0 sec. 4.2.4: every state but fmi2Fatal's
_PARAMETERS_SETTABLE = (INSTANTIATED, INITIALIZATION)
_INPUTS_SETTABLE = (INSTANTIATED, INITIALIZATION, STEPPING)

TIME_RTOL = 1e-2
"""A doStep's currentCommunicationPoint must equal the FMU's time (start time plus the
compensated sum of accepted steps, exact to an ulp) within TIME_RTOL * step plus
_TIME_ROUND |t| (at least 8 ulp of t).  Chosen: masters computing t_k = t0 + k h or
stepping on a grid differ by a few ulp; one summing t += h drifts (measured for h = 1 ms:
1.7e-5 of a step after 1e6 steps, 1.6e-3 after 1e7), and a skipped or repeated step is
100 times above the bound."""

_TIME_ROUND = 8 * 2.0 ** -52
_INF = math.inf
_ANY_STEP = math.ulp(0.0)   # the smallest positive double: a step >= it is a step > 0


SHIM_STATUS_FUNCTION = "drillcosim_fmi_status"
"""``int f(int status)`` of the FMU's linux64 front: sets the status (an fmi2Status) that
the front answers for the call in progress on this thread, unless pythonfmu's is worse."""


SHIM_EXCHANGE_FUNCTION = "drillcosim_fmi_exchange"
"""``int f(const Exchange *table, size_t size)`` of the front: hands the front of the
instance being created the slave's exchange table (:class:`_Exchange`); 1 if taken."""


class _Exchange(ctypes.Structure):
    """The table through which the front answers the exchange of a macro step itself
    (fmi_shim.c, the same layout): the state's flags, the output and input arrays and, per
    value reference, the index of a Real output, an Integer output and a Real input (-1:
    none).  Kept current by :meth:`SteppedSlave._share`."""

    _fields_ = [("readable", ctypes.c_int32), ("settable", ctypes.c_int32),
                ("n", ctypes.c_int32), ("unused", ctypes.c_int32),
                ("y", ctypes.c_void_p), ("u", ctypes.c_void_p), ("real_out", ctypes.c_void_p),
                ("integer_out", ctypes.c_void_p), ("real_in", ctypes.c_void_p)]


def _front(resources: str | None, ident: str) -> tuple:
    """(status function, exchange function) of the front if the host runs this instance
    through it, else (None, None).

    The front is ``binaries/linux64/<ident>.so`` beside the resources folder, looked up
    with RTLD_NOLOAD (only a library the host has loaded) and closed again at once: the
    host keeps it loaded as long as the instance lives."""
    if not resources or not sys.platform.startswith("linux"):
        return None, None
    path = os.path.join(os.path.dirname(os.path.normpath(resources)), "binaries", "linux64",
                        f"{ident}.so")
    try:
        lib = ctypes.PyDLL(path, mode=os.RTLD_NOLOAD | os.RTLD_NOW)
    except OSError:
        return None, None
    try:   # None: pythonfmu's own binary
        status = getattr(lib, SHIM_STATUS_FUNCTION, None)
        exchange = getattr(lib, SHIM_EXCHANGE_FUNCTION, None)
        if exchange is not None:
            exchange.argtypes = (ctypes.c_void_p, ctypes.c_size_t)
        return status, exchange
    finally:
        _ctypes.dlclose(lib._handle)


class _Unusable:
    """What a refused fmi2GetFMUstate or an unreadable fmi2DeSerializeFMUstate hands out:
    no state, the cause, and the owner (weakly; None after deserialization) so that using
    it can be refused in its log."""

    __slots__ = ("owner", "cause")

    def __init__(self, owner, cause: str):
        self.owner, self.cause = owner, cause


def _same(a, b) -> bool:
    """Equal parameter values, a NaN equal to a NaN (as a state saved in memory has it)."""
    return a == b or (a != a and b != b)


def _variables_structure(cls) -> list:
    """The part of an instance's structure its class fixes: [name, type, causality] of
    each variable, in value-reference order."""
    return [[v.name, v.fmi_type, v.causality] for v in cls.variables]


def _malformed(cls, fmi: dict) -> list[str]:
    """The FMI-layer entries of a deserialized state of ``cls`` that are missing, malformed
    or unknown (the values :meth:`SteppedSlave._get_fmu_state` saves)."""
    count = {k: sum(v.causality == k for v in cls.variables) for k in ("input", "output")}
    params = {v.name for v in cls.variables if v.causality == "parameter"}
    u, y = fmi.get("u"), fmi.get("y")
    ok = {
        "state": fmi.get("state") in _SAVED_STATE_CALLS,
        "t": type(fmi.get("t")) is float, "t_low": type(fmi.get("t_low")) is float,
        "error": fmi.get("error") is None or type(fmi.get("error")) is str,
        "inputs_unchecked": type(fmi.get("inputs_unchecked")) is bool,
        "params": isinstance(fmi.get("params"), dict) and set(fmi["params"]) == params,
        "u": isinstance(u, np.ndarray) and u.dtype == np.float64 and u.shape == (count["input"],),
        "y": isinstance(y, np.ndarray) and y.dtype == np.float64 and y.shape == (count["output"],),
    }
    return [k for k, good in ok.items() if not good] + sorted(set(fmi) - set(ok))


class SteppedSlave(Fmi2Slave):
    """Thin FMI 2.0 co-simulation slave over a stepper (see the module docstring).

    Lifecycle: ``__init__`` only registers variables at their start values (pythonfmu
    instantiates the class at build time to read them, and on fmi2Instantiate / fmi2Reset,
    so a reset slave is a new one); enterInitializationMode builds the stepper (grids, numba
    warm-up), again after each parameter set in initialization mode, and
    exitInitializationMode refuses a build that failed; doStep checks state, time and
    inputs, then steps.  Value references follow the order of ``variables``.  All state
    lives on the instance.
    """

    variables: ClassVar[tuple[Var, ...]] = ()
    model_options: ClassVar[dict[str, bool]] = {"canGetAndSetFMUstate": True,
                                                 "canSerializeFMUstate": True}
    """CoSimulation attributes of the model description that differ from pythonfmu's
    defaults (the saved-state calls below)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # parameter values; replaced, never changed in place (saved states share it)
        self._params = {v.name: v.start for v in self.variables if v.causality == "parameter"}
        self._input_names = tuple(v.name for v in self.variables if v.causality == "input")
        self._output_names = tuple(v.name for v in self.variables if v.causality == "output")
        self._u = np.array([float(v.start) for v in self.variables if v.causality == "input"])
        self._u_view = memoryview(self._u)   # item assignment at half numpy's cost
        self._inputs_unchecked = True   # inputs not yet checked finite (see do_step)
        self._y = np.array([float(v.start) for v in self.variables if v.causality == "output"])
        self._stepper = None
        self._build_failure: str | None = None   # why the last build failed (see _build)
        self._past_init = False   # a successful exitInitializationMode: the parameters are fixed
        self._shim, hand_over = _front(self.resources, type(self).__name__)
        self._error: str | None = None   # the first refused call (error state)
        self._t, self._t_low = 0.0, 0.0   # the FMU's time, compensated (Neumaier) sum
        self._ref = weakref.ref(self)   # the owner of the states it saves
        self._set_structure(None)
        self._enter(INSTANTIATED)
        # value reference -> (source kind, index or name), per FMI type, for get and set
        self._getters = {t.__name__: {} for t in _FMI_TYPES.values()}
        self._setters = {t.__name__: {} for t in _FMI_TYPES.values()}
        index = {"output": iter(range(len(self._y))), "input": iter(range(len(self._u)))}
        for v in self.variables:
            var = self._fmi_variable(v)
            self.register_variable(var)
            key = v.name if v.causality == "parameter" else next(index[v.causality])
            entry = (_SOURCES.index(v.causality), key)
            self._getters[v.fmi_type][var.value_reference] = entry
            if v.causality != "output":
                self._setters[v.fmi_type][var.value_reference] = entry
        # the exchange of every macro step: Real outputs and inputs, by value reference
        self._real_outputs = {vr: key for vr, (kind, key) in self._getters["Real"].items()
                              if _SOURCES[kind] == "output"}
        self._real_inputs = {vr: key for vr, (kind, key) in self._setters["Real"].items()
                             if _SOURCES[kind] == "input"}
        self._exchange = self._exchange_table(hand_over)
        self._share()

    _exchange = None   # the front's exchange table (None: the front forwards every call)

    def _exchange_table(self, hand_over) -> _Exchange | None:
        """The exchange table (:class:`_Exchange`) handed to the front with ``hand_over``
        (its exchange function); None without a front or if it refuses the table.  The
        index arrays live as long as the instance (the front reads them)."""
        if hand_over is None:
            return None
        n = 1 + max(vr for table in self._getters.values() for vr in table)
        tables = {}
        for field, fmi_type, kind in (("real_out", "Real", "output"),
                                      ("integer_out", "Integer", "output"),
                                      ("real_in", "Real", "input")):
            tables[field] = table = np.full(n, -1, dtype=np.int32)
            for vr, (source, key) in self._getters[fmi_type].items():
                if _SOURCES[source] == kind:
                    table[vr] = key
        self._exchange_arrays = tables
        x = _Exchange(n=n, u=self._u.ctypes.data,
                      **{field: table.ctypes.data for field, table in tables.items()})
        return x if hand_over(ctypes.byref(x), ctypes.sizeof(x)) else None

    def _share(self) -> None:
        """Bring the front's exchange table up to date: the state's flags of the hot get /
        set paths and the output array (the front forwards every get while it is not
        contiguous).  Called on every state change and when the output array is replaced."""
        x = self._exchange
        if x is not None:
            x.readable, x.settable = self._gettable, self._inputs_settable
            x.y = self._y.ctypes.data if self._y.flags.c_contiguous else None

    @staticmethod
    def _fmi_variable(v: Var):
        # pythonfmu reads the start value through the getter when it writes the
        # modelDescription; the get_*/set_* overrides below never call the accessors.
        description = f"{v.description} [{v.unit_attr}]" if v.unit_attr else v.description
        return _FMI_TYPES[type(v.start)](
            v.name, causality=getattr(Fmi2Causality, v.causality),
            variability=getattr(Fmi2Variability, v.variability),
            description=description or None, getter=lambda: v.start)

    # --- state machine ------------------------------------------------------------------

    def _enter(self, state: str) -> None:
        self._state = state
        self._gettable = state in _GETTABLE   # flags of the hot get / set paths
        self._inputs_settable = state in _INPUTS_SETTABLE
        self._share()

    def _log(self, message: str, status: Fmi2Status) -> str:
        self.log(_fmi_text(message), status)
        return message

    def _fail(self, where: str, cause: str, status: Fmi2Status) -> str:
        return self._log(f"{self.instance_name}: {where} failed: {cause}", status)

    def _refuse(self, call: str, cause: str) -> None:
        """A call FMI 2.0 answers with fmi2Error: log it, answer fmi2Error through the
        front, enter the error state (the first refusal is kept and named by every later
        doStep)."""
        message = self._log(f"{self.instance_name}: {call} refused: {cause}", Fmi2Status.error)
        if self._shim is not None:
            self._shim(Fmi2Status.error.value)
        if self._state != FATAL:
            self._error = self._error or message
            self._enter(ERROR)

    def _allowed(self, call: str, states: tuple[str, ...]) -> bool:
        """True in ``states``; else the call is refused (:meth:`_refuse`)."""
        if self._state in states:
            return True
        self._refuse(call, f"not allowed in state {self._state!r} (FMI 2.0: only in "
                           f"{' / '.join(states)})")
        return False

    def _raise_fatal(self, where: str, exc: Exception):
        """Log and raise ``exc`` as a broken component's fmi2Fatal, keeping the instance
        freeable: after a Python exception pythonfmu 0.7 releases one reference each to
        the instance, its class and its log queue but keeps using them, and releases them
        again in fmi2FreeInstance (PySlaveInstance::handle_py_exception).  The front
        never calls pythonfmu again after its fmi2Fatal; without the front one reference
        each is taken here for pythonfmu."""
        message = self._fail(where, f"{type(exc).__name__}: {exc}", Fmi2Status.fatal)
        self._enter(FATAL)
        if self._shim is None:
            for obj in (self, type(self), self.log_queue):
                ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
        raise ComponentError(_fmi_text(message)) from exc

    # --- values -------------------------------------------------------------------------

    def _get(self, fmi_type: str, vrs) -> list:
        """The checked get: refused outside the readable states or for a reference that is
        not of ``fmi_type`` (the values are still returned, NaN / 0 / "" for wrong ones)."""
        table, cast = self._getters[fmi_type], _CASTS[fmi_type]
        sources = (self._y.tolist(), self._u.tolist(), self._params)
        values, wrong = [], []
        for vr in vrs:
            entry = table.get(vr)
            if entry is None:
                wrong.append(vr)
                values.append(_PLACEHOLDER[fmi_type])
            else:
                values.append(cast(sources[entry[0]][entry[1]]))
        if self._allowed(f"fmi2Get{fmi_type}", _GETTABLE) and wrong:
            self._refuse(f"fmi2Get{fmi_type}", f"valueReference {wrong} is not a "
                                               f"{fmi_type} variable")
        return values

    def _set(self, fmi_type: str, vrs, values) -> None:
        """The checked set: all values or none (a refused set changes nothing)."""
        call = f"fmi2Set{fmi_type}"
        if not self._allowed(call, _INPUTS_SETTABLE):
            return
        table, cast = self._setters[fmi_type], _CASTS[fmi_type]
        entries = [table.get(vr) for vr in vrs]
        wrong = [vr for vr, e in zip(vrs, entries) if e is None]
        if wrong:
            return self._refuse(call, f"valueReference {wrong} is not a settable {fmi_type} "
                                      f"(a parameter or an input)")
        fixed = [key for kind, key in entries if _SOURCES[kind] == "parameter"]
        if fixed and self._state not in _PARAMETERS_SETTABLE:
            return self._refuse(call, f"parameter {', '.join(fixed)} is fixed; set it before "
                                      f"exitInitializationMode")
        params = dict(self._params) if fixed else self._params
        for (kind, key), value in zip(entries, values):
            if _SOURCES[kind] == "input":
                self._u[key] = value
                self._inputs_unchecked = True
            else:
                params[key] = cast(value)
        self._params = params
        if fixed and self._state == INITIALIZATION:
            self._build()

    def get_real(self, vrs):
        if self._gettable:
            y = self._y.tolist()
            try:   # outputs only, the exchange of every macro step
                return [y[i] for i in map(self._real_outputs.__getitem__, vrs)]
            except KeyError:
                pass
        return self._get("Real", vrs)

    def get_integer(self, vrs):
        return self._get("Integer", vrs)

    def get_boolean(self, vrs):
        return self._get("Boolean", vrs)

    def get_string(self, vrs):
        return self._get("String", vrs)

    def set_real(self, vrs, values):
        if self._inputs_settable:
            index, u = self._real_inputs, self._u_view
            try:   # inputs only, the exchange of every macro step
                for vr, value in zip(vrs, values):
                    u[index[vr]] = value
            except KeyError:   # parameters, or a wrong reference: the checked path (sets again)
                pass
            else:
                if not math.isfinite(sum(values)):   # NaN / inf (or an overflow)
                    self._inputs_unchecked = True
                return
        self._set("Real", vrs, values)

    def set_integer(self, vrs, values):
        self._set("Integer", vrs, values)

    def set_boolean(self, vrs, values):
        self._set("Boolean", vrs, values)

    def set_string(self, vrs, values):
        self._set("String", vrs, values)

    # --- saved state ---------------------------------------------------------------------

    def _structure_of(self, fields) -> tuple[dict, str]:
        """(structure, fingerprint) of this instance with the component's state ``fields``
        (None: no component): its variables and the component's state layout."""
        structure = {"variables": _variables_structure(type(self)),
                     "component": None if fields is None else fields.structure}
        return structure, fingerprint(structure)

    def _set_structure(self, fields) -> None:
        """The instance's structure, which a saved state must share (:meth:`_structure_of`)."""
        self._structure, self._fingerprint = self._structure_of(fields)

    def _get_fmu_state(self):
        if not self._allowed("fmi2GetFMUstate", _SAVED_STATE_CALLS):
            return _Unusable(self._ref, "it was handed out by a refused fmi2GetFMUstate")
        fmi = {"state": self._state, "t": self._t, "t_low": self._t_low, "error": self._error,
               "inputs_unchecked": self._inputs_unchecked, "params": self._params,
               "u": self._u.copy(), "y": self._y.copy()}
        if self._past_init:
            return SavedState(self._ref, type(self).__name__, self._structure,
                              self._fingerprint, fmi, self._stepper.state_fields.save())
        # before exitInitializationMode the stepper is a function of the parameters alone
        return SavedState(self._ref, type(self).__name__, *self._structure_of(None), fmi, None)

    def _unfit(self, state) -> str | None:
        """Why ``state`` cannot be restored into this instance (module doc), or None."""
        if not isinstance(state, SavedState):
            return state.cause if isinstance(state, _Unusable) else (
                f"{type(state).__name__} is not a saved state of a drillcosim FMU")
        if state.model != type(self).__name__:
            return f"it is a state of a {state.model} FMU, this instance is a {type(self).__name__}"
        if state.fingerprint != self._fingerprint:
            if state.component is None:   # saved before exitInitializationMode
                diff = differences(state.structure.get("variables"),
                                   self._structure["variables"], "variables")
            elif not self._past_init:
                return (f"it was saved after fmi2ExitInitializationMode and this instance is in "
                        f"state {self._state!r}; restore it after fmi2ExitInitializationMode")
            else:
                diff = differences(state.structure, self._structure)
            if diff:
                return "its structure differs from this instance's: " + "; ".join(diff)
        saved = state.fmi["params"]
        if state.component is not None and saved != self._params:
            diff = [f"{k} = {saved[k]!r} in the saved state, {v!r} here"
                    for k, v in self._params.items() if not _same(saved[k], v)]
            if diff:
                return "fixed parameters differ: " + "; ".join(diff)
        return None

    def _set_fmu_state(self, state):
        call = "fmi2SetFMUstate"
        if not self._allowed(call, _SAVED_STATE_CALLS):
            return
        cause = self._unfit(state)
        if cause is None and state.component is not None:
            try:   # a part checks its own entries before anything changes
                self._stepper.state_fields.restore(state.component)
            except (ValueError, KeyError, TypeError) as exc:
                cause = f"the component's state does not fit: {exc}"
        if cause is not None:
            return self._refuse(call, f"{cause}; nothing was restored")
        fmi = state.fmi
        self._past_init = state.component is not None
        if state.component is None:   # back to before exitInitializationMode
            self._stepper, self._y = None, fmi["y"].copy()
            self._set_structure(None)
        else:
            np.copyto(self._y, fmi["y"])
        np.copyto(self._u, fmi["u"])
        self._params, self._error = fmi["params"], fmi["error"]
        self._t, self._t_low = fmi["t"], fmi["t_low"]
        self._inputs_unchecked = fmi["inputs_unchecked"]
        self._enter(_STATES[_STATES.index(fmi["state"])])   # the constant: doStep tests `is`
        if self._state is INITIALIZATION:   # its stepper, as enterInitializationMode built it
            self._build()

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        # called on the class (twice: size, then bytes); the state names its instance, in
        # whose log a refusal goes (none if it is gone or the state was deserialized)
        ours = isinstance(state, (SavedState, _Unusable))
        owner = state.owner() if ours and state.owner is not None else None
        call = "fmi2SerializeFMUstate"
        if isinstance(state, SavedState):
            if owner is None or owner._allowed(call, _SAVED_STATE_CALLS):
                return state.to_bytes()
        elif owner is not None:
            owner._refuse(call, f"the state cannot be serialized: {state.cause}")
        return b""

    @classmethod
    def _fmu_state_from_bytes(cls, data: bytes):
        """The state in ``data``, or an unusable one naming why (refused when it is set:
        pythonfmu calls this on the class, with no instance to log to)."""
        try:
            state = SavedState.from_bytes(data)
        except StateFormatError as exc:
            return _Unusable(None, f"the serialized state cannot be read: {exc}")
        if state.model == cls.__name__:
            bad = _malformed(cls, state.fmi)
            if bad:
                return _Unusable(None, f"the serialized state's FMI-layer entries {bad} are "
                                       f"missing or malformed")
        return state

    # --- lifecycle ----------------------------------------------------------------------

    def make_stepper(self, params: dict[str, Any]) -> Stepper:
        """Build the stepper from the parameter values (called in initialization mode)."""
        raise NotImplementedError(f"{type(self).__name__} must implement make_stepper")

    @classmethod
    def parameter_values(cls, given: Mapping[str, Any]) -> dict[str, Any]:
        """The parameter values an instance builds its stepper from: the declared start
        values, with those of ``given`` (e.g. a system file's) cast to their FMI types."""
        params = {v.name: v.start for v in cls.variables if v.causality == "parameter"}
        params.update({k: type(params[k])(v) for k, v in given.items() if k in params})
        return params

    def _bind(self, stepper) -> str | None:
        """Take the stepper's output array; return a failure cause if it breaks the contract."""
        for kind, names in (("inputs", self._input_names), ("outputs", self._output_names)):
            theirs = tuple(getattr(stepper, kind, ()))
            if theirs != names:
                return (f"stepper {type(stepper).__name__}.{kind} = {theirs} differs from the "
                        f"slave's {kind} {names}")
        y = getattr(stepper, "y", None)
        if not (isinstance(y, np.ndarray) and y.dtype == np.float64 and y.shape == self._y.shape):
            return (f"stepper {type(stepper).__name__}.y must be a float64 array of shape "
                    f"{self._y.shape}, got {y!r}")
        fields = getattr(stepper, "state_fields", None)
        if not (callable(getattr(fields, "save", None)) and callable(getattr(fields, "restore", None))
                and isinstance(getattr(fields, "structure", None), dict)):
            return (f"stepper {type(stepper).__name__}.state_fields must have save(), restore() "
                    f"and a structure dict (drillcosim.fmus.common.state.StateFields), got "
                    f"{fields!r}")
        self._stepper, self._y = stepper, y
        self._share()
        self._min_step = float(getattr(stepper, "min_step", _ANY_STEP))
        self._set_structure(fields)
        return _non_finite("output", self._output_names, y.tolist())

    def setup_experiment(self, start_time: float, stop_time=None, tolerance=None):
        if not self._allowed("fmi2SetupExperiment", (INSTANTIATED,)):
            return
        if not math.isfinite(start_time):
            return self._refuse("fmi2SetupExperiment", f"startTime = {start_time!r} is not finite")
        self._t, self._t_low = float(start_time), 0.0

    def _build(self) -> None:
        """Build and bind the stepper from the parameters set so far, keeping the cause of a
        failure for exitInitializationMode.  Every output is an initial unknown (initial =
        "calculated", listed in ModelStructure/InitialUnknowns), which FMI 2.0 (sec. 2.2.7,
        4.2.4) computes in initialization mode: a master reading the outputs there gets the
        initial outputs, not the declared start values (fmpy's container FMU transfers its
        connections there and not again before its first step).  After a failed build the
        outputs keep their previous values."""
        try:
            self._build_failure = self._bind(self.make_stepper(dict(self._params)))
        except Exception as exc:
            self._build_failure = f"{type(exc).__name__}: {exc}"

    def enter_initialization_mode(self):
        if self._allowed("fmi2EnterInitializationMode", (INSTANTIATED,)):
            self._enter(INITIALIZATION)
            self._build()

    def exit_initialization_mode(self):
        """A parameter the stepper rejected (its last build) is a refused call (error state)."""
        call = "fmi2ExitInitializationMode"
        if not self._allowed(call, (INITIALIZATION,)):
            return
        if self._build_failure is not None:
            return self._refuse(call, self._build_failure)
        self._past_init = True
        self._enter(STEPPING)

    def terminate(self):
        if self._allowed("fmi2Terminate", (STEPPING, STEP_FAILED)):
            self._enter(TERMINATED)

    _min_step = _ANY_STEP
    """The shortest communication step: the stepper's ``min_step`` if it has one (the
    shortest step its grids resolve, e.g. drillcosim.fmus.common.substeps.Substeps), else
    any step > 0."""

    def _step_range(self) -> str:
        """The allowed communication steps, as the refusal names them."""
        if self._min_step == _ANY_STEP:
            return "(0, inf) s"
        return f"[{self._min_step!r}, inf) s (the shortest step this FMU's grids resolve)"

    def _refuse_step(self, t: float, dt: float) -> bool:
        """Refuse a doStep in the wrong state, with a step outside [_min_step, inf) or off
        the FMU's time (the test is in :meth:`do_step`); False."""
        if self._state == ERROR:
            self._refuse(_step_text(t, dt), f"the instance is in the error state after: "
                                            f"{self._error}; reset or free it")
        elif self._state is not STEPPING:
            self._allowed("fmi2DoStep", (STEPPING,))
        elif not math.isfinite(t):
            self._refuse(_step_text(t, dt), f"currentCommunicationPoint = {t!r} s is not finite")
        elif not self._min_step <= dt < math.inf:
            self._refuse(_step_text(t, dt), f"communicationStepSize = {dt!r} s is outside the "
                                            f"allowed range {self._step_range()}")
        else:
            own = self._t + self._t_low
            self._refuse(_step_text(t, dt), f"currentCommunicationPoint = {t!r} s differs from "
                                            f"the FMU's time {own!r} s (start time plus the "
                                            f"accepted steps) by {t - own!r} s; allowed: "
                                            f"{TIME_RTOL!r} of the step")
        return False

    def do_step(self, current_time: float, step_size: float) -> bool:
        """One communication step: refused (error state) in the wrong state or at the
        wrong time; fmi2Discard with the state unchanged for a non-finite input; the
        stepper's refusal or a non-finite output is fmi2Discard in the step-failed state
        (the stepper may have advanced part of the step)."""
        t = self._t
        own = t + self._t_low
        # False for NaN, an infinite time or step, a step below _min_step (or <= 0) and a
        # time off TIME_RTOL
        if not (self._state is STEPPING and self._min_step <= step_size < _INF
                and abs(current_time - own) <= TIME_RTOL * step_size + _TIME_ROUND * abs(own)):
            return self._refuse_step(current_time, step_size)
        if self._inputs_unchecked:   # an input set since the last check may be NaN / inf
            cause = _non_finite("input", self._input_names, self._u.tolist())
            if cause is not None:
                self._fail(_step_text(current_time, step_size), cause, Fmi2Status.discard)
                return False
            self._inputs_unchecked = False
        try:
            ok, cause = self._stepper.step(current_time, step_size, self._u)
        except Exception as exc:
            self._raise_fatal(_step_text(current_time, step_size), exc)
        if ok and not math.isfinite(sum(self._y.tolist())):   # NaN / inf (or an overflow)
            cause = _non_finite("output", self._output_names, self._y.tolist())
            ok = cause is None
        if not ok:
            self._fail(_step_text(current_time, step_size), cause, Fmi2Status.discard)
            self._enter(STEP_FAILED)
            return False
        s = t + step_size   # the FMU's time, Neumaier's compensated sum
        self._t_low += (t - s) + step_size if abs(t) >= step_size else (step_size - s) + t
        self._t = s
        return True

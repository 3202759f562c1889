"""FMI 2.0 co-simulation slave plumbing shared by the three components.

A component's slave class derives from :class:`SteppedSlave`, lists its interface
as a tuple of :class:`Var` and builds its stepper in :meth:`SteppedSlave.make_stepper`;
everything else (registration, FMI calls, failures) is done here once::

    class Pipe(SteppedSlave):
        description = "Drill pipe, wave PDEs (5.2)-(5.4)"
        variables = (*parameter_vars(DrillPipeParams),
                     Var.input("V_L", 0.0, "m/s", "axial velocity at the pipe-BHA interface"),
                     Var.output("W_L", 0.0, "N", "axial force at the interface"))

        def make_stepper(self, params):
            return PipeStepper(build_params(DrillPipeParams, params))

The stepper contract (duck-typed, see :class:`Stepper`):

- ``step(t, dt, inputs) -> (ok, message)`` advances from ``t`` to ``t + dt`` with the
  inputs (a mapping name -> value, held over the step); sub-stepping inside ``dt`` is
  the stepper's business.  ``ok = False`` is a step it could not take (the slave
  answers fmi2Discard and logs ``message``); an exception is a broken component.
- ``outputs() -> mapping`` gives every declared output by name; it is read once after
  construction (initial outputs) and after each successful step, so outputs only
  change in exitInitializationMode and doStep (no direct feedthrough).

FMI lifecycle as mapped here:

- ``__init__`` only registers variables (pythonfmu instantiates the class at build
  time to read start values, and again on fmi2Instantiate / fmi2Reset): no arrays,
  no numba compilation.  fmi2Reset creates a fresh Python object, so a reset slave
  is exactly a new one.
- ``exit_initialization_mode`` calls ``make_stepper`` with the parameter values (the
  place to allocate grids and warm numba), then reads the initial outputs.
- ``do_step`` passes the inputs, checks the result and that every Real output is
  finite; nothing is clamped or hidden.  A failed step logs one message naming
  component, time and cause; ``False`` becomes fmi2Discard.  An exception is logged
  the same way and re-raised; pythonfmu 0.7 reports every Python exception as
  fmi2Fatal (its C++ layer has no fmi2Error path for Python errors).
- Value references follow registration order, i.e. the order of ``variables``;
  masters resolve variables by name.  All state lives on the instance (no
  module-level mutable state), so several instances can share one process.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar, Mapping, Protocol

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real, String

_FMI_TYPES = {float: Real, int: Integer, bool: Boolean, str: String}
_ANNOTATIONS = {"float": float, "int": int, "bool": bool, "str": str}


@dataclasses.dataclass(frozen=True)
class Var:
    """One scalar FMU variable: name, causality, start value (its Python type gives the
    FMI type: float -> Real, int -> Integer, bool -> Boolean, str -> String), unit and
    description.

    Parameters are ``fixed`` (read once, when the stepper is built); Real inputs and
    outputs are ``continuous``, the other types ``discrete``.
    """

    name: str
    causality: str
    start: float | int | bool | str
    unit: str = ""
    description: str = ""

    def __post_init__(self):
        if self.causality not in ("parameter", "input", "output"):
            raise ValueError(f"Var {self.name!r}: causality = {self.causality!r} is not allowed; "
                             f"choose one of ['input', 'output', 'parameter']")
        if type(self.start) not in _FMI_TYPES:
            raise ValueError(f"Var {self.name!r}: start = {self.start!r} is a "
                             f"{type(self.start).__name__}; use float, int, bool or str")
        if self.causality != "parameter" and isinstance(self.start, str):
            raise ValueError(f"Var {self.name!r}: String variables must be parameters")

    @classmethod
    def parameter(cls, name: str, start, unit: str = "", description: str = "") -> "Var":
        return cls(name, "parameter", start, unit, description)

    @classmethod
    def input(cls, name: str, start, unit: str = "", description: str = "") -> "Var":
        return cls(name, "input", start, unit, description)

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
    """What :class:`SteppedSlave` needs from a component's stepper."""

    def step(self, t: float, dt: float, inputs: Mapping[str, Any]) -> tuple[bool, str]: ...

    def outputs(self) -> Mapping[str, Any]: ...


class ComponentError(RuntimeError):
    """A component failed; the message names component, FMI call, time and cause."""


def _step_text(t: float, dt: float) -> str:
    return f"doStep from t = {t!r} s over dt = {dt!r} s"


def _fmi_text(message: str) -> str:
    """pythonfmu passes log messages to the FMI logger as a printf format: escape '%'."""
    return message.replace("%", "%%")


class SteppedSlave(Fmi2Slave):
    """Thin FMI 2.0 co-simulation slave over a stepper (see the module docstring)."""

    variables: ClassVar[tuple[Var, ...]] = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._params = {v.name: v.start for v in self.variables if v.causality == "parameter"}
        self._inputs = {v.name: v.start for v in self.variables if v.causality == "input"}
        self._outputs = {v.name: v.start for v in self.variables if v.causality == "output"}
        self._stepper = None
        self._fixed = [False]   # parameters frozen (set in exitInitializationMode)
        self._casts = {v.name: type(v.start) for v in self.variables if v.causality == "output"}
        # value reference -> (store, name) / setter, per FMI type, for the get/set calls
        self._getters = {t.__name__: {} for t in _FMI_TYPES.values()}
        self._setters = {t.__name__: {} for t in _FMI_TYPES.values()}
        for v in self.variables:
            var = self._fmi_variable(v)
            self.register_variable(var)
            self._getters[v.fmi_type][var.value_reference] = (self._store(v), v.name)
            if var.setter is not None:
                self._setters[v.fmi_type][var.value_reference] = var.setter

    def _store(self, v: Var) -> dict:
        return {"parameter": self._params, "input": self._inputs, "output": self._outputs}[v.causality]

    def _fmi_variable(self, v: Var):
        # The accessors capture the value stores, never ``self``: no reference cycles, so
        # the instance is freed as soon as pythonfmu lets go of it (fmi2FreeInstance,
        # fmi2Reset), not left to the garbage collector.
        store = self._store(v)
        name, cast, fixed, instance = v.name, type(v.start), self._fixed, self.instance_name

        def getter():
            return store[name]

        if v.causality == "parameter":
            def setter(value):
                if fixed[0]:
                    raise ComponentError(f"{instance}: parameter {name} is fixed; "
                                         f"set it before exitInitializationMode")
                store[name] = cast(value)
        elif v.causality == "input":
            def setter(value):
                store[name] = cast(value)
        else:
            setter = None
        description = f"{v.description} [{v.unit_attr}]" if v.unit_attr else v.description
        return _FMI_TYPES[cast](
            name, causality=getattr(Fmi2Causality, v.causality),
            variability=getattr(Fmi2Variability, v.variability),
            description=description or None, getter=getter, setter=setter)

    # pythonfmu's get_*/set_* look each variable up and call its accessor; these use the
    # tables built in __init__ (same type checks, a few times faster per value).
    def _get(self, fmi_type: str, vrs) -> list:
        table = self._getters[fmi_type]
        try:
            return [store[name] for store, name in map(table.__getitem__, vrs)]
        except KeyError as exc:
            raise TypeError(f"{self.instance_name}: variable with valueReference={exc.args[0]} "
                            f"is not of type {fmi_type}") from None

    def _set(self, fmi_type: str, vrs, values) -> None:
        table = self._setters[fmi_type]
        for vr, value in zip(vrs, values):
            if vr not in table:
                raise TypeError(f"{self.instance_name}: variable with valueReference={vr} is "
                                f"not a settable {fmi_type} (a parameter or an input)")
            table[vr](value)

    def get_real(self, vrs):
        return self._get("Real", vrs)

    def get_integer(self, vrs):
        return self._get("Integer", vrs)

    def get_boolean(self, vrs):
        return self._get("Boolean", vrs)

    def get_string(self, vrs):
        return self._get("String", vrs)

    def set_real(self, vrs, values):
        self._set("Real", vrs, values)

    def set_integer(self, vrs, values):
        self._set("Integer", vrs, values)

    def set_boolean(self, vrs, values):
        self._set("Boolean", vrs, values)

    def set_string(self, vrs, values):
        self._set("String", vrs, values)

    def make_stepper(self, params: dict[str, Any]) -> Stepper:
        """Build the stepper from the parameter values (called in exitInitializationMode)."""
        raise NotImplementedError(f"{type(self).__name__} must implement make_stepper")

    def _fail(self, where: str, cause: str, status: Fmi2Status) -> str:
        message = f"{self.instance_name}: {where} failed: {cause}"
        self.log(_fmi_text(message), status)
        return message

    def _read_outputs(self) -> str | None:
        """Copy the stepper's outputs; return a failure cause, or None if all is well."""
        values = self._stepper.outputs()
        try:
            new = {name: cast(values[name]) for name, cast in self._casts.items()}
        except KeyError as missing:
            return f"stepper gives no output {missing.args[0]!r}"
        # one sum is finite when every value is; only then look for the culprit (a sum can
        # also overflow with finite terms)
        if not math.isfinite(sum(v for v in new.values() if isinstance(v, float))):
            bad = next((n for n, v in new.items() if isinstance(v, float)
                        and not math.isfinite(v)), None)
            if bad is not None:
                return f"output {bad} = {new[bad]!r} is not finite"
        self._outputs.update(new)
        return None

    def exit_initialization_mode(self):
        where = "exitInitializationMode"
        try:
            self._fixed[0] = True
            self._stepper = self.make_stepper(dict(self._params))
            cause = self._read_outputs()
        except Exception as exc:
            cause = f"{type(exc).__name__}: {exc}"
        if cause is not None:
            raise ComponentError(_fmi_text(self._fail(where, cause, Fmi2Status.error)))

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            ok, cause = self._stepper.step(current_time, step_size, self._inputs)
            if ok:
                cause = self._read_outputs()
        except Exception as exc:
            message = self._fail(_step_text(current_time, step_size),
                                 f"{type(exc).__name__}: {exc}", Fmi2Status.error)
            raise ComponentError(_fmi_text(message)) from exc
        if cause is None:
            return True
        self._fail(_step_text(current_time, step_size), cause, Fmi2Status.discard)
        return False

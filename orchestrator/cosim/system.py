"""System description files: which FMUs, how they are connected, how they are run.

A system file is TOML::

    start_time = 0.0              # s, default 0
    stop_time = 10.0              # s; stop_time - start_time must be a whole number of macro steps
    macro_step = 1e-3             # s, > 0
    algorithm = "gauss-seidel"    # or "jacobi"
    order = ["pipe", "bitrock", "bha"]   # Gauss-Seidel order; default: order of [components]
    outputs = ["pipe.T_0", "bha.V_b"]    # what to record; default: every output of every component
    connections = [
        ["pipe.W_L", "bha.W_L"],  # [from output, to input]
        ["bha.V_L", "pipe.V_L"],
    ]

    [components.pipe]
    fmu = "build/fmus/DrillPipe.fmu"     # relative to the system file
    parameters = { L = 1000.0 }          # parameters and input start values, by variable name

The drill-string files list pipe, bitrock, bha in that order, the Gauss-Seidel order
of Algorithm 5.1.  Everything is checked against the FMUs' model descriptions; each
problem raises :class:`SystemFileError` naming the file, the field and what is
allowed.  The macro grid is t_k = start_time + k * macro_step, k = 0..n_steps, with
n_steps = round((stop_time - start_time) / macro_step); a ratio further than 1e-9
(relative) from an integer is an error, so the last grid point is stop_time up to
round-off.
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from drillcosim.fmus.common.validation import ParameterError

ALGORITHMS = ("gauss-seidel", "jacobi")
_TOP_KEYS = {"start_time", "stop_time", "macro_step", "algorithm", "order", "outputs",
             "connections", "components"}
_COMPONENT_KEYS = {"fmu", "parameters"}
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_CONNECTABLE = ("Real", "Integer", "Boolean")
_PY_TYPES = {"Real": (float, int), "Integer": (int,), "Boolean": (bool,), "String": (str,)}


class SystemFileError(ParameterError):
    """A system description is invalid; the message names file, field and what is allowed."""


@dataclass(frozen=True)
class Component:
    """One FMU instance: its name, FMU file and parameter / input-start values."""

    name: str
    fmu: Path
    parameters: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    """Output ``source`` of one component feeds input ``target`` of another, as (component, variable)."""

    source: tuple[str, str]
    target: tuple[str, str]


@dataclass(frozen=True)
class System:
    """A validated system description (see the module docstring)."""

    components: tuple[Component, ...]
    connections: tuple[Connection, ...]
    start_time: float
    stop_time: float
    macro_step: float
    n_steps: int
    algorithm: str
    order: tuple[str, ...]
    outputs: tuple[tuple[str, str], ...]
    source: str = "<dict>"

    def component(self, name: str) -> Component:
        return next(c for c in self.components if c.name == name)

    def describe(self) -> dict[str, Any]:
        """Plain data for result metadata."""
        return dict(source=self.source, start_time=self.start_time, stop_time=self.stop_time,
                    macro_step=self.macro_step, n_steps=self.n_steps, algorithm=self.algorithm,
                    order=list(self.order),
                    components={c.name: dict(fmu=str(c.fmu), parameters=dict(c.parameters))
                                for c in self.components},
                    connections=[[".".join(c.source), ".".join(c.target)] for c in self.connections],
                    outputs=[".".join(o) for o in self.outputs])


def load_system(path) -> System:
    """Read and validate a TOML system file."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise SystemFileError(f"{path}: cannot read the system file: {exc}") from None
    return parse_system(data, base_dir=path.parent, source=str(path))


def _number(where: str, value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SystemFileError(f"{where}: {name} = {value!r} is not a finite number")
    return float(value)


def _ref(where: str, field_name: str, text, variables: dict[str, dict]) -> tuple[str, Any]:
    """Split "component.variable" and look it up; return ((component, variable), model variable)."""
    if not isinstance(text, str) or "." not in text:
        raise SystemFileError(f"{where}: {field_name} = {text!r} is not of the form 'component.variable'")
    comp, var = text.split(".", 1)
    if comp not in variables:
        raise SystemFileError(f"{where}: {field_name} = {text!r} names an unknown component "
                              f"{comp!r}; components are {sorted(variables)}")
    if var not in variables[comp]:
        raise SystemFileError(f"{where}: {field_name} = {text!r}: component {comp!r} has no "
                              f"variable {var!r}; it has {sorted(variables[comp])}")
    return (comp, var), variables[comp][var]


def parse_system(data: dict, base_dir=".", source: str = "<dict>") -> System:
    """Validate a system description given as plain data (what :func:`load_system` reads).

    FMU paths are relative to ``base_dir``.
    """
    from fmpy import read_model_description

    where = source
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise SystemFileError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(_TOP_KEYS)}")

    start = _number(where, data.get("start_time", 0.0), "start_time")
    if "stop_time" not in data:
        raise SystemFileError(f"{where}: stop_time is missing")
    stop = _number(where, data["stop_time"], "stop_time")
    if "macro_step" not in data:
        raise SystemFileError(f"{where}: macro_step is missing")
    h = _number(where, data["macro_step"], "macro_step")
    if h <= 0.0:
        raise SystemFileError(f"{where}: macro_step = {h!r} is outside the allowed range (0, inf)")
    if stop <= start:
        raise SystemFileError(f"{where}: stop_time = {stop!r} must be greater than start_time = {start!r}")
    ratio = (stop - start) / h
    n_steps = round(ratio)
    if n_steps < 1 or abs(ratio - n_steps) > 1e-9 * max(1.0, ratio):
        raise SystemFileError(f"{where}: stop_time - start_time = {stop - start!r} s is not a whole "
                              f"number of macro steps macro_step = {h!r} s ({ratio!r} steps)")

    algorithm = data.get("algorithm", "gauss-seidel")
    if algorithm not in ALGORITHMS:
        raise SystemFileError(f"{where}: algorithm = {algorithm!r} is not allowed; choose one of {list(ALGORITHMS)}")

    raw_components = data.get("components")
    if not isinstance(raw_components, dict) or not raw_components:
        raise SystemFileError(f"{where}: [components] is missing or empty")
    components, variables, descriptions = [], {}, {}
    for name, spec in raw_components.items():
        cw = f"{where}: components.{name}"
        if not _NAME.match(name):
            raise SystemFileError(f"{cw}: the component name must be an identifier (letters, digits, _)")
        if not isinstance(spec, dict):
            raise SystemFileError(f"{cw}: must be a table with keys {sorted(_COMPONENT_KEYS)}")
        bad = set(spec) - _COMPONENT_KEYS
        if bad:
            raise SystemFileError(f"{cw}: unknown key(s) {sorted(bad)}; allowed: {sorted(_COMPONENT_KEYS)}")
        if not isinstance(spec.get("fmu"), str):
            raise SystemFileError(f"{cw}.fmu is missing or not a path string")
        fmu = (Path(base_dir) / spec["fmu"]).resolve()
        if not fmu.is_file():
            raise SystemFileError(f"{cw}.fmu = {spec['fmu']!r}: no such file {fmu}")
        if fmu not in descriptions:
            try:
                descriptions[fmu] = read_model_description(str(fmu))
            except Exception as exc:
                raise SystemFileError(f"{cw}.fmu = {spec['fmu']!r}: not a readable FMU: {exc}") from None
        md = descriptions[fmu]
        if md.fmiVersion != "2.0" or md.coSimulation is None:
            raise SystemFileError(f"{cw}.fmu = {spec['fmu']!r}: not an FMI 2.0 co-simulation FMU")
        variables[name] = {v.name: v for v in md.modelVariables}
        params = spec.get("parameters", {})
        if not isinstance(params, dict):
            raise SystemFileError(f"{cw}.parameters must be a table of variable = value")
        components.append(Component(name, fmu, dict(params)))

    connections, connected_inputs = [], set()
    raw_connections = data.get("connections", [])
    if not isinstance(raw_connections, list):
        raise SystemFileError(f"{where}: connections must be a list of [output, input] pairs")
    for i, pair in enumerate(raw_connections):
        cw = f"{where}: connections[{i}]"
        if not (isinstance(pair, list) and len(pair) == 2):
            raise SystemFileError(f"{cw} = {pair!r} is not an [output, input] pair")
        src, sv = _ref(cw, "output", pair[0], variables)
        dst, dv = _ref(cw, "input", pair[1], variables)
        if sv.causality != "output":
            raise SystemFileError(f"{cw}: {pair[0]!r} is not an output (causality {sv.causality!r})")
        if dv.causality != "input":
            raise SystemFileError(f"{cw}: {pair[1]!r} is not an input (causality {dv.causality!r})")
        if sv.type != dv.type or sv.type not in _CONNECTABLE:
            raise SystemFileError(f"{cw}: cannot connect {sv.type} {pair[0]!r} to {dv.type} "
                                  f"{pair[1]!r}; connect Real, Integer or Boolean of equal type")
        if dst in connected_inputs:
            raise SystemFileError(f"{cw}: input {pair[1]!r} is already connected")
        connected_inputs.add(dst)
        connections.append(Connection(src, dst))

    for comp in components:
        for var, value in comp.parameters.items():
            cw = f"{where}: components.{comp.name}.parameters.{var}"
            if var not in variables[comp.name]:
                raise SystemFileError(f"{cw}: component {comp.name!r} has no variable {var!r}; "
                                      f"it has {sorted(variables[comp.name])}")
            v = variables[comp.name][var]
            if v.causality not in ("parameter", "input"):
                raise SystemFileError(f"{cw}: only parameters and input start values can be set, "
                                      f"{var!r} has causality {v.causality!r}")
            if (comp.name, var) in connected_inputs:
                raise SystemFileError(f"{cw}: input {var!r} is connected; its value comes from the connection")
            if (v.type not in _PY_TYPES or isinstance(value, bool) != (v.type == "Boolean")
                    or not isinstance(value, _PY_TYPES[v.type])):
                raise SystemFileError(f"{cw} = {value!r}: {var!r} is of type {v.type}")
            if isinstance(value, float) and not math.isfinite(value):
                raise SystemFileError(f"{cw} = {value!r} is not finite")

    names = [c.name for c in components]
    order = data.get("order", names)
    if not isinstance(order, list) or sorted(map(str, order)) != sorted(names):
        raise SystemFileError(f"{where}: order = {order!r} must list each component once: {names}")

    if "outputs" in data:
        raw_outputs = data["outputs"]
        if not isinstance(raw_outputs, list) or not raw_outputs:
            raise SystemFileError(f"{where}: outputs must be a non-empty list of 'component.output'")
        outputs = []
        for i, text in enumerate(raw_outputs):
            ref, v = _ref(f"{where}: outputs[{i}]", "output", text, variables)
            if v.causality != "output" or v.type not in _CONNECTABLE:
                raise SystemFileError(f"{where}: outputs[{i}] = {text!r} is not a Real, Integer or "
                                      f"Boolean output (causality {v.causality!r}, type {v.type})")
            if ref in outputs:
                raise SystemFileError(f"{where}: outputs[{i}] = {text!r} is listed twice")
            outputs.append(ref)
    else:
        outputs = [(c, n) for c in names for n, v in variables[c].items()
                   if v.causality == "output" and v.type in _CONNECTABLE]

    return System(tuple(components), tuple(connections), start, stop, h, n_steps, algorithm,
                  tuple(order), tuple(outputs), source)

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
    limits = { "bitrock.d" = [-0.1, 0.1] }   # optional state bounds of Real outputs

    [components.pipe]
    fmu = "build/fmus/DrillPipe.fmu"     # relative to the system file
    parameters = { L = 1000.0 }          # parameters and input start values, by variable name

The drill-string files list pipe, bitrock, bha in that order, the Gauss-Seidel order
of Algorithm 5.1.  Everything is checked against the FMUs' model descriptions (and
their min / max attributes); each problem raises :class:`SystemFileError` naming the
file, the field and what is allowed.  A project FMU whose slave class the host imports
also gets its parameters checked by the component's own validation (the stepper its
exitInitializationMode would build), so a bad value is reported here, with file,
component, key, value and range, not as an fmi2Error at initialization.

The macro grid is t_k = start_time + k * macro_step, k = 0..n_steps, with n_steps =
round((stop_time - start_time) / macro_step); a ratio further than 1e-9 (relative)
from an integer is an error, so the last grid point is stop_time up to round-off.
A BitRock component gets the default bound |d| <= bit.a (:data:`DEFAULT_LIMITS`).
An input that a project FMU declares required (its start value is no operating value: the
pipe's rig inputs, the top drive's load torque) must be connected or given a value; a
system leaving one unset is refused, naming it (:func:`required_inputs`).
"""
from __future__ import annotations

import importlib
import json
import math
import re
import tomllib
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from drillcosim.fmus.common.validation import ParameterError

ALGORITHMS = ("gauss-seidel", "jacobi")
_TOP_KEYS = {"start_time", "stop_time", "macro_step", "algorithm", "order", "outputs",
             "connections", "components", "limits"}
_COMPONENT_KEYS = {"fmu", "parameters"}
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_CONNECTABLE = ("Real", "Integer", "Boolean")
_PY_TYPES = {"Real": (float, int), "Integer": (int,), "Boolean": (bool,), "String": (str,)}
_FIELD = re.compile(r"^(\w+)\.([\w.]+) = ")

DEFAULT_LIMITS = {
    "BitRock": ("d", "bit.a", "chosen: |d| <= bit radius a; a depth of cut per revolution "
                "beyond the bit's radius (nominal ~1 mm, Fig. 5.11) is no drilling regime of "
                "the laws 5.8, 5.11: a diverging coupling, or the bit far off bottom"),
}
"""Model identifier -> (output, parameter giving its bound b, why): |output| <= b."""


class SystemFileError(ParameterError):
    """A system description is invalid; the message names file, field and what is allowed."""


@dataclass(frozen=True)
class Component:
    """One FMU instance: its name, FMU file, parameter / input-start values, model identifier."""

    name: str
    fmu: Path
    parameters: dict[str, Any] = field(default_factory=dict)
    model: str = ""


@dataclass(frozen=True)
class Connection:
    """Output ``source`` of one component feeds input ``target`` of another, as (component, variable)."""

    source: tuple[str, str]
    target: tuple[str, str]


@dataclass(frozen=True)
class Limit:
    """Bound lo <= component.variable <= hi of a Real output, checked every macro step."""

    ref: tuple[str, str]
    lo: float
    hi: float
    why: str = "system file"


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
    limits: tuple[Limit, ...] = ()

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
                    outputs=[".".join(o) for o in self.outputs],
                    limits={".".join(x.ref): [x.lo, x.hi, x.why] for x in self.limits})


def load_system(path) -> System:
    """Read and validate a TOML system file."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise SystemFileError(f"{path}: cannot read the system file: {exc}") from None
    return parse_system(data, base_dir=path.parent, source=str(path))


def parse_system(data: dict, base_dir=".", source: str = "<dict>") -> System:
    """Validate a system description given as plain data (what :func:`load_system` reads).

    FMU paths are relative to ``base_dir``.
    """
    where = source
    if not isinstance(data, dict):
        raise SystemFileError(f"{where}: a system description is a table, got {type(data).__name__}")
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise SystemFileError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(_TOP_KEYS)}")
    start, stop, h, n_steps = _macro_grid(where, data)
    algorithm = data.get("algorithm", "gauss-seidel")
    if algorithm not in ALGORITHMS:
        raise SystemFileError(f"{where}: algorithm = {algorithm!r} is not allowed; choose one of {list(ALGORITHMS)}")
    components, variables = _components(where, data.get("components"), Path(base_dir))
    connections = _connections(where, data.get("connections", []), variables)
    connected = {c.target for c in connections}
    for comp in components:
        _check_parameters(f"{where}: components.{comp.name}.parameters", comp,
                          variables[comp.name], connected)
        _check_required(where, comp, connected)
        _check_with_component(where, comp)
    from drillcosim.cosim.conventions import check_weights   # imports this module
    check_weights(where, components, connections)
    names = [c.name for c in components]
    order = data.get("order", names)
    if not isinstance(order, list) or sorted(map(str, order)) != sorted(names):
        raise SystemFileError(f"{where}: order = {order!r} must list each component once: {names}")
    outputs = _outputs(where, data, names, variables)
    limits = _limits(where, data.get("limits", {}), components, variables)
    return System(tuple(components), tuple(connections), start, stop, h, n_steps, algorithm,
                  tuple(order), tuple(outputs), source, tuple(limits))


def _number(where: str, value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SystemFileError(f"{where}: {name} = {value!r} is not a finite number")
    return float(value)


def _macro_grid(where: str, data: dict) -> tuple[float, float, float, int]:
    """start_time, stop_time, macro_step and the number of macro steps (module doc)."""
    start = _number(where, data.get("start_time", 0.0), "start_time")
    for key in ("stop_time", "macro_step"):
        if key not in data:
            raise SystemFileError(f"{where}: {key} is missing")
    stop = _number(where, data["stop_time"], "stop_time")
    h = _number(where, data["macro_step"], "macro_step")
    if h <= 0.0:
        raise SystemFileError(f"{where}: macro_step = {h!r} is outside the allowed range (0, inf)")
    if stop <= start:
        raise SystemFileError(f"{where}: stop_time = {stop!r} must be greater than start_time = {start!r}")
    ratio = (stop - start) / h
    if not math.isfinite(ratio):
        raise SystemFileError(f"{where}: (stop_time - start_time) / macro_step = {ratio!r} is not finite")
    n_steps = round(ratio)
    if n_steps < 1 or abs(ratio - n_steps) > 1e-9 * max(1.0, ratio):
        raise SystemFileError(f"{where}: stop_time - start_time = {stop - start!r} s is not a whole "
                              f"number of macro steps macro_step = {h!r} s ({ratio!r} steps)")
    return start, stop, h, n_steps


def _components(where: str, raw, base_dir: Path) -> tuple[list[Component], dict[str, dict]]:
    """The components and, per component, its model variables by name."""
    from fmpy import read_model_description

    if not isinstance(raw, dict) or not raw:
        raise SystemFileError(f"{where}: [components] is missing or empty")
    components, variables, descriptions = [], {}, {}
    for name, spec in raw.items():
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
        fmu = (base_dir / spec["fmu"]).resolve()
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
        components.append(Component(name, fmu, dict(params), md.coSimulation.modelIdentifier))
    return components, variables


def _ref(where: str, field_name: str, text, variables: dict[str, dict]) -> tuple[tuple[str, str], Any]:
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


def _connections(where: str, raw, variables: dict[str, dict]) -> list[Connection]:
    """The [output, input] pairs: causality, equal connectable types, each input once."""
    if not isinstance(raw, list):
        raise SystemFileError(f"{where}: connections must be a list of [output, input] pairs")
    connections, connected = [], set()
    for i, pair in enumerate(raw):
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
        if dst in connected:
            raise SystemFileError(f"{cw}: input {pair[1]!r} is already connected")
        connected.add(dst)
        connections.append(Connection(src, dst))
    return connections


def _check_parameters(where: str, comp: Component, variables: dict, connected: set) -> None:
    """Each value names a parameter or unconnected input, has its type and is inside the
    model description's min / max."""
    for var, value in comp.parameters.items():
        cw = f"{where}.{var}"
        if var not in variables:
            raise SystemFileError(f"{cw}: component {comp.name!r} has no variable {var!r}; "
                                  f"it has {sorted(variables)}")
        v = variables[var]
        if v.causality not in ("parameter", "input"):
            raise SystemFileError(f"{cw}: only parameters and input start values can be set, "
                                  f"{var!r} has causality {v.causality!r}")
        if (comp.name, var) in connected:
            raise SystemFileError(f"{cw}: input {var!r} is connected; its value comes from the connection")
        if (v.type not in _PY_TYPES or isinstance(value, bool) != (v.type == "Boolean")
                or not isinstance(value, _PY_TYPES[v.type])):
            raise SystemFileError(f"{cw} = {value!r}: {var!r} is of type {v.type}")
        if isinstance(value, float) and not math.isfinite(value):
            raise SystemFileError(f"{cw} = {value!r} is not finite")
        lo, hi = (None if x is None else float(x) for x in (v.min, v.max))
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise SystemFileError(f"{cw} = {value!r} is outside the allowed range "
                                  f"[{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}]")


def _manifest(fmu: Path) -> dict:
    """The manifest of a project FMU (resources/drillcosim_fmu.json, written by
    drillcosim.cosim.build), or {} for an FMU from elsewhere."""
    try:
        with zipfile.ZipFile(fmu) as z:
            manifest = json.loads(z.read("resources/drillcosim_fmu.json"))
    except (KeyError, OSError, ValueError, zipfile.BadZipFile):
        return {}
    return manifest if isinstance(manifest, dict) else {}


def required_inputs(fmu: Path) -> tuple[str, ...]:
    """The inputs a project FMU declares required (its manifest's ``required_inputs``: no
    meaningful start value, see drillcosim.fmus.common.fmi.Var); () for other FMUs."""
    names = _manifest(fmu).get("required_inputs", [])
    return tuple(n for n in names if isinstance(n, str)) if isinstance(names, list) else ()


def _check_required(where: str, comp: Component, connected: set) -> None:
    """Refuse a component whose required input is neither connected nor given a value."""
    missing = [v for v in required_inputs(comp.fmu)
               if (comp.name, v) not in connected and v not in comp.parameters]
    if missing:
        raise SystemFileError(
            f"{where}: components.{comp.name}: required input(s) "
            f"{', '.join(f'{comp.name}.{v}' for v in missing)} of {comp.model} neither connected "
            f"nor given a value; connect an output to each or set it in "
            f"components.{comp.name}.parameters")


def project_slave(fmu: Path):
    """The host's own slave class of a project FMU (the class its manifest,
    resources/drillcosim_fmu.json, names in the components' package), else None: an FMU
    from elsewhere is checked by its model description only."""
    manifest = _manifest(fmu)
    try:
        module, name = manifest["module"], manifest["class"]
    except KeyError:
        return None
    if not isinstance(module, str) or not isinstance(name, str):
        return None
    try:
        cls = getattr(importlib.import_module(f"drillcosim.fmus.{module}"), name, None)
    except ImportError:
        return None
    return cls if hasattr(cls, "variables") and hasattr(cls, "make_stepper") else None


def _check_with_component(where: str, comp: Component) -> None:
    """Build the component's stepper from its parameters, as its exitInitializationMode
    will; a rejection becomes a SystemFileError naming file, component, key, value, range."""
    cls = project_slave(comp.fmu)
    if cls is None:
        return
    types = {v.name: v.fmi_type for v in cls.variables if v.causality == "parameter"}
    try:
        cls(instance_name=comp.name).make_stepper(cls.parameter_values(comp.parameters))
    except Exception as exc:
        text = f"{exc}" if isinstance(exc, ParameterError) else f"{type(exc).__name__}: {exc}"
        raise SystemFileError(f"{where}: components.{comp.name}.parameters"
                              f"{_culprit(text, comp.parameters, types)}: {text}") from None


def _culprit(text: str, given: dict, keys) -> str:
    """".key = value" of the parameter a validation message names ("Cls.field = ..."), the
    file's own value preferred; "" when the message names a derived quantity."""
    found = _FIELD.match(text)
    if not found:
        return ""
    fld = found.group(2)
    names = [k for k in keys if k == fld or k.endswith("." + fld)]
    mine = [k for k in names if k in given]
    key = (mine or names or [None])[0]
    if key is None:
        return ""
    return f".{key} = {given[key]!r}" if key in given else f".{key} (default)"


def _outputs(where: str, data: dict, names: list[str], variables: dict) -> list[tuple[str, str]]:
    """The recorded outputs: the file's list, or every connectable output."""
    if "outputs" not in data:
        return [(c, n) for c in names for n, v in variables[c].items()
                if v.causality == "output" and v.type in _CONNECTABLE]
    raw = data["outputs"]
    if not isinstance(raw, list) or not raw:
        raise SystemFileError(f"{where}: outputs must be a non-empty list of 'component.output'")
    outputs = []
    for i, text in enumerate(raw):
        ref, v = _ref(f"{where}: outputs[{i}]", "output", text, variables)
        if v.causality != "output" or v.type not in _CONNECTABLE:
            raise SystemFileError(f"{where}: outputs[{i}] = {text!r} is not a Real, Integer or "
                                  f"Boolean output (causality {v.causality!r}, type {v.type})")
        if ref in outputs:
            raise SystemFileError(f"{where}: outputs[{i}] = {text!r} is listed twice")
        outputs.append(ref)
    return outputs


def _limits(where: str, raw, components: list[Component], variables: dict) -> list[Limit]:
    """The file's bounds, then the defaults (:data:`DEFAULT_LIMITS`) of outputs it leaves."""
    if not isinstance(raw, dict):
        raise SystemFileError(f"{where}: limits must be a table of 'component.output' = [lo, hi]")
    limits = []
    for text, pair in raw.items():
        lw = f"{where}: limits.{text}"
        ref, v = _ref(lw, "limit", text, variables)
        if v.causality != "output" or v.type != "Real":
            raise SystemFileError(f"{lw}: only Real outputs can be bounded (causality "
                                  f"{v.causality!r}, type {v.type})")
        if not (isinstance(pair, list) and len(pair) == 2):
            raise SystemFileError(f"{lw} = {pair!r} is not a [lo, hi] pair")
        lo, hi = (_number(lw, x, "bound") for x in pair)
        if not lo < hi:
            raise SystemFileError(f"{lw} = {pair!r}: lo must be below hi")
        limits.append(Limit(ref, lo, hi))
    bounded = {x.ref for x in limits}
    for comp in components:
        default = DEFAULT_LIMITS.get(comp.model)
        if default is None or (comp.name, default[0]) in bounded:
            continue
        var, param, why = default
        value = comp.parameters.get(param, variables[comp.name][param].start)
        limits.append(Limit((comp.name, var), -float(value), float(value), why))
    return limits

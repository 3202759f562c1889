"""SSP 1.0 packages of system files: export, read, and runs of a package in libcosim and fmpy.

A package (``drillcosim ssp export SYSTEM.toml OUT.ssp``) is a zip holding the system's
FMUs as ``resources/<name>.fmu`` and ``SystemStructure.ssd``:

- one ssd:Component per system component (source = its FMU), with connectors for the
  inputs that are connected, every output and the parameters that are set, each of the
  kind its variable's causality is (SSP 1.0); an input that is set but not connected (the
  rig's H_0, Omega_0) is set by the parameter binding only (fmpy pairs every input
  connector with a connection, and takes a wrong one for an unconnected input);
- the connections;
- the parameter and input-start values as one inline ssv:ParameterSet per component (a
  ParameterBinding's ssd:ParameterValues, which fmpy's read_ssd and libcosim's SSP loader
  both read; Real values written with repr(), so they read back bit for bit);
- the default experiment (startTime, stopTime) and, in its annotation of type
  :data:`RUN_ANNOTATION`, what SSP 1.0 cannot say: the macro step, the algorithm, the
  Gauss-Seidel order, the recorded outputs and the limits the file sets.

Reading a package (:func:`read_ssp`, :func:`open_ssp`; ``drillcosim run OUT.ssp``) gives
the same :class:`~drillcosim.cosim.system.System` as the system file, the FMUs extracted
to a folder: the package is checked against the SSP 1.0 schemas (those fmpy carries) and
against the FMUs (a connector or parameter names a variable of the component's FMU, with
its causality and type), then turned into the system file's data and checked by
:func:`~drillcosim.cosim.system.parse_system`.  What the master cannot run (connectors and
parameters of the System itself, nested systems, signal dictionaries, parameter files and
mappings, units, transformations on connections) is refused with the element's line, as
is every other problem: one :class:`SspError` naming the package, the element and what
is allowed.

The same package in two other masters; both are Jacobi:

- libcosim (:func:`simulate_ssp_libcosim`): its SSP loader reads the components, the
  parameter bindings and the connections; the step (integer nanoseconds) comes from the
  annotation.  Its fixed-step algorithm is Jacobi (see :mod:`drillcosim.cosim.libcosim`).
- fmpy (:func:`simulate_ssp_fmpy`): ``fmpy.ssp.simulation.simulate_ssp`` steps every
  component from t_k with the connector values of the last exchange, then copies every
  connection's output to its input: Jacobi with the constant step it is given, at time
  points summed step by step.  As of fmpy 0.3.x it does not apply the package's parameter
  bindings (only its ``parameter_set`` argument), cannot set String variables ("Unsupported
  type: String"), sets a Boolean from text as ``value != 0.0`` (so "false" is true), and
  starts every connector at 0.0 with no exchange before the first step, so the first step
  would take zero inputs.  The runner gives it the bindings read by fmpy's own read_ssd as
  ``parameter_set`` (Booleans converted from their text) and, for the call only, lets its
  setter set Strings and makes its first doStep start from the outputs after
  initialization copied along the connections (the master's initialization, step 3).

All three agree with the master's ``algorithm = "jacobi"`` bit for bit, not only to
round-off, although libcosim's step sizes (from integer nanoseconds) and fmpy's time
points (a running sum) differ from the master's h and t_k by ulps: each component steps
with its own internal dt, m = round(h / dt) times (``drillcosim.fmus.common.substeps``),
and uses the communication time only to check it against its own clock, so those ulps
do not reach the numbers.  libcosim's record starts at t_1 (it initializes inside its
first step) and fmpy labels the values after the step from t_k with t_k; both runners
return t_1 .. t_N.
"""
from __future__ import annotations

import contextlib
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from lxml import etree

from drillcosim.cosim.system import System, SystemFileError, load_system, parse_system

SSD = "SystemStructure.ssd"
RUN_ANNOTATION = "org.drillcosim.run"
"""The annotation type of the run settings SSP 1.0 has no element for (module doc)."""
RUN_NAMESPACE = "urn:drillcosim:ssp:run:1"
"""XML namespace of the run annotation; chosen: a URN the project owns, versioned."""
FMU_TYPE = "application/x-fmu-sharedlibrary"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "dc": RUN_NAMESPACE}
_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")   # SSP 1.0 types
_READ = {"Real": float, "Integer": int, "Boolean": lambda s: s in ("true", "1"), "String": str}
_PARSER = etree.XMLParser(resolve_entities=False, no_network=True)   # chosen: no outside content
_UNREAD = (   # (XPath from the ssd:System, what it is): features the master cannot run
    ("ssd:Connectors | ssd:ParameterBindings | ssd:SignalDictionaries",
     "connectors, parameter bindings and signal dictionaries of the System itself"),
    ("ssd:Elements/*[not(self::ssd:Component)]", "elements other than components"),
    (f"ssd:Elements/ssd:Component[@type and @type != '{FMU_TYPE}']",
     "components other than FMUs"),
    ("ssd:Elements/ssd:Component/ssd:ParameterBindings/ssd:ParameterBinding[@source or "
     "@prefix or ssd:ParameterMapping or (@type and @type != 'application/x-ssp-parameter-set')"
     " or count(ssd:ParameterValues/*) != 1 or not(ssd:ParameterValues/ssv:ParameterSet)]",
     "parameter bindings other than one inline ssv:ParameterSet (no source file, prefix or "
     "mapping)"),
    ("ssd:Elements/ssd:Component//*[@unit]", "units (values are in the FMU's own units)"),
    ("ssd:Connections/ssd:Connection[not(@startElement) or not(@endElement)]",
     "connections to the System's own connectors"),
    ("ssd:Connections/ssd:Connection/*[not(self::ssd:Annotations or "
     "self::ssd:ConnectionGeometry)]", "transformations on connections"),
)



class SspError(SystemFileError):
    """An SSP package is invalid or not runnable; the message names the package, the
    element and what is allowed."""


def _q(tag: str) -> str:
    """'ssd:System' -> '{namespace}System'."""
    prefix, name = tag.split(":")
    return f"{{{NS[prefix]}}}{name}"


def _sub(parent, tag: str, **attrs):
    return etree.SubElement(parent, _q(tag), attrs)


def _variables(fmu) -> dict:
    """The model variables of an FMU file by name."""
    from fmpy import read_model_description

    return {v.name: v for v in read_model_description(str(fmu)).modelVariables}


# --- export -----------------------------------------------------------------------------

def export_ssp(system: System | str | Path, out) -> Path:
    """Write ``system`` (a System or a system file) as the SSP package ``out`` (module doc);
    the package is written to a temporary file first, so ``out`` is whole or untouched."""
    if not isinstance(system, System):
        system = load_system(system)
    out = Path(out)
    resources = _resources(system)
    ssd = etree.tostring(_ssd(system, resources), xml_declaration=True, encoding="UTF-8",
                         pretty_print=True)
    _check_schema(etree.fromstring(ssd), "SystemStructureDescription.xsd", f"{out}: {SSD}")
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(out.name + ".partial")
    try:
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(SSD, ssd)
            for fmu, name in resources.items():
                z.write(fmu, name)
        partial.replace(out)
    finally:
        partial.unlink(missing_ok=True)
    return out


def _resources(system: System) -> dict[Path, str]:
    """FMU file -> its name in the package: resources/<file name>, made unique with the
    component's name when two different files share a name."""
    names: dict[Path, str] = {}
    for comp in system.components:
        if comp.fmu in names:
            continue
        name = f"resources/{comp.fmu.name}"
        if name in names.values():
            name = f"resources/{comp.fmu.stem}_{comp.name}{comp.fmu.suffix}"
        names[comp.fmu] = name
    return names


def _ssd(system: System, resources: dict[Path, str]):
    """The SystemStructureDescription element of ``system``."""
    name = Path(system.source).stem or "system"
    root = etree.Element(_q("ssd:SystemStructureDescription"), nsmap=NS, version="1.0",
                         name=name, generationTool="drillcosim")
    ssd_system = _sub(root, "ssd:System", name=name)
    elements = _sub(ssd_system, "ssd:Elements")
    connected = {c.target for c in system.connections}
    for comp in system.components:
        _component(elements, comp, resources[comp.fmu], connected, system.source)
    if system.connections:
        connections = _sub(ssd_system, "ssd:Connections")
        for c in system.connections:
            _sub(connections, "ssd:Connection", startElement=c.source[0],
                 startConnector=c.source[1], endElement=c.target[0], endConnector=c.target[1])
    experiment = _sub(root, "ssd:DefaultExperiment", startTime=repr(system.start_time),
                      stopTime=repr(system.stop_time))
    annotation = _sub(_sub(experiment, "ssd:Annotations"), "ssc:Annotation", type=RUN_ANNOTATION)
    _run_settings(annotation, system)
    return root


def _component(elements, comp, source: str, connected: set, where: str) -> None:
    """The ssd:Component of ``comp``: its connectors and its parameter binding."""
    variables = _variables(comp.fmu)
    el = _sub(elements, "ssd:Component", name=comp.name, source=source, type=FMU_TYPE)
    ports = [v for v in variables.values() if v.causality == "output"
             or (v.causality == "input" and (comp.name, v.name) in connected)
             or (v.causality == "parameter" and v.name in comp.parameters)]
    if ports:
        connectors = _sub(el, "ssd:Connectors")
        for v in ports:
            _sub(_sub(connectors, "ssd:Connector", name=v.name, kind=v.causality), f"ssc:{v.type}")
    if not comp.parameters:
        return
    values = _sub(_sub(_sub(el, "ssd:ParameterBindings"), "ssd:ParameterBinding"),
                  "ssd:ParameterValues")
    parameters = _sub(_sub(values, "ssv:ParameterSet", version="1.0", name=comp.name),
                      "ssv:Parameters")
    for key, value in comp.parameters.items():
        fmi_type = variables[key].type
        try:
            _sub(_sub(parameters, "ssv:Parameter", name=key), f"ssv:{fmi_type}",
                 value=_text(fmi_type, value))
        except ValueError:
            raise SspError(f"{where}: components.{comp.name}.parameters.{key} = {value!r}: "
                           f"XML 1.0 cannot hold its characters; allowed: text without "
                           f"control characters other than tab and line breaks") from None


def _text(fmi_type: str, value) -> str:
    """A value as SSV text: Real by repr() (reads back bit for bit), Boolean as xs:boolean."""
    if fmi_type == "Real":
        return repr(float(value))
    if fmi_type == "Boolean":
        return "true" if value else "false"
    return str(value)


def _run_settings(annotation, system: System) -> None:
    """The dc:Run element: macro step, algorithm, order, recorded outputs, the file's limits
    (the default limits are derived again when the package is read)."""
    run = _sub(annotation, "dc:Run", macroStep=repr(system.macro_step), algorithm=system.algorithm)
    for name in system.order:
        _sub(run, "dc:Step", component=name)
    for ref in system.outputs:
        _sub(run, "dc:Record", output=".".join(ref))
    for limit in system.limits:
        if limit.why == "system file":
            _sub(run, "dc:Limit", output=".".join(limit.ref), lo=repr(limit.lo), hi=repr(limit.hi))


# --- read -------------------------------------------------------------------------------

def read_ssp(path, unpack_dir) -> System:
    """The System of the SSP package ``path``, its FMUs extracted to ``unpack_dir`` (which
    must outlive the runs of the System); raises :class:`SspError` (module doc)."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
            if SSD not in names:
                raise SspError(f"{path}: {SSD} is missing; an SSP package holds it at its root "
                               f"(this one holds {names[:10]})")
            text = z.read(SSD)
            root = _root(text, f"{path}: {SSD}")
            data = _system_data(root, f"{path}: {SSD}", set(names))
            z.extractall(unpack_dir)
    except (OSError, zipfile.BadZipFile) as exc:
        raise SspError(f"{path}: not a readable SSP package (a zip file): {exc}") from None
    _check_against_fmus(root, f"{path}: {SSD}", Path(unpack_dir))
    return parse_system(data, base_dir=unpack_dir, source=str(path))


@contextlib.contextmanager
def open_ssp(path):
    """``with open_ssp(path) as system:`` the package's System, its FMUs in a temporary
    folder that is removed when the block ends."""
    with tempfile.TemporaryDirectory(prefix="drillcosim_ssp_") as tmp:
        yield read_ssp(path, tmp)


@contextlib.contextmanager
def open_system(path):
    """``with open_system(path) as system:`` a system file (TOML) or an SSP package (.ssp)."""
    if Path(path).suffix.lower() == ".ssp":
        with open_ssp(path) as system:
            yield system
    else:
        yield load_system(path)


def _schema_dir() -> Path:
    import fmpy.ssp

    return Path(fmpy.ssp.__file__).parent / "schema"


def _check_schema(element, xsd: str, where: str) -> None:
    """``element`` valid against the SSP 1.0 schema ``xsd``, else SspError with the first
    violation (lxml names the element and what the schema allows)."""
    schema = etree.XMLSchema(file=str(_schema_dir() / xsd))
    if not schema.validate(element):
        error = schema.error_log[0]
        raise SspError(f"{where} line {error.line}: not valid SSP 1.0 ({xsd}): {error.message}")


def _root(text: bytes, where: str):
    """The parsed, schema-checked SSD root with the features the master cannot run
    refused, each inline parameter set checked against the parameter-values schema (the
    SSD schema admits any content there)."""
    try:
        root = etree.fromstring(text, _PARSER)
    except etree.XMLSyntaxError as exc:
        raise SspError(f"{where}: not well-formed XML: {exc}") from None
    _check_schema(root, "SystemStructureDescription.xsd", where)
    system = root.find("ssd:System", NS)
    for xpath, what in _UNREAD:
        found = system.xpath(xpath, namespaces=NS)
        if found:
            raise SspError(f"{where} line {found[0].sourceline}: <{etree.QName(found[0]).localname}>: "
                           f"{what} are not supported; allowed: FMU components with "
                           f"connectors and inline parameter values, connected to each other")
    for pset in system.iterfind(".//ssv:ParameterSet", NS):
        _check_schema(etree.fromstring(etree.tostring(pset)), "SystemStructureParameterValues.xsd",
                      f"{where} (ParameterSet {pset.get('name')!r} at line {pset.sourceline})")
    return root


def _system_data(root, where: str, members: set) -> dict:
    """The system file's data (the layout of drillcosim.cosim.system) of a checked SSD."""
    system = root.find("ssd:System", NS)
    components = {}
    for el in system.iterfind("ssd:Elements/ssd:Component", NS):
        name, source = el.get("name"), el.get("source")
        if name in components:
            raise SspError(f"{where} line {el.sourceline}: Component {name!r} is named twice; "
                           f"allowed: one name per component")
        if source not in members:
            raise SspError(f"{where} line {el.sourceline}: Component {name!r}: source "
                           f"{source!r} is not in the package; allowed: a file it holds, "
                           f"e.g. resources/<name>.fmu")
        params = {}
        for p in el.iterfind(".//ssv:Parameter", NS):
            kind, typed = _typed(p)
            params[p.get("name")] = _READ.get(kind, str)(typed.get("value"))
        components[name] = {"fmu": source, "parameters": params}
    connections = [[f"{c.get('startElement')}.{c.get('startConnector')}",
                    f"{c.get('endElement')}.{c.get('endConnector')}"]
                   for c in system.iterfind("ssd:Connections/ssd:Connection", NS)]
    return dict(_experiment(root, where), components=components, connections=connections)


def _experiment(root, where: str) -> dict:
    """start_time, stop_time and the run annotation's settings."""
    experiment = root.find("ssd:DefaultExperiment", NS)
    run = None if experiment is None else experiment.find(
        f"ssd:Annotations/ssc:Annotation[@type='{RUN_ANNOTATION}']/dc:Run", NS)
    if run is None or experiment.get("stopTime") is None:
        raise SspError(f"{where}: ssd:DefaultExperiment with a stopTime and an annotation of "
                       f"type {RUN_ANNOTATION!r} (macro step, algorithm; written by "
                       f"`drillcosim ssp export`) is missing; SSP 1.0 has no macro step")
    data = dict(start_time=float(experiment.get("startTime", "0")),
                stop_time=float(experiment.get("stopTime")),
                macro_step=_attribute(run, "macroStep", float, where),
                algorithm=_attribute(run, "algorithm", str, where), limits={})
    lists = {"Step": ("order", "component"), "Record": ("outputs", "output")}
    for child in run:
        tag = etree.QName(child)
        if tag.namespace != RUN_NAMESPACE or tag.localname not in ("Step", "Record", "Limit"):
            raise SspError(f"{where} line {child.sourceline}: <{tag.localname}> in the "
                           f"{RUN_ANNOTATION} annotation; allowed: dc:Step, dc:Record, dc:Limit")
        if tag.localname == "Limit":
            data["limits"][_attribute(child, "output", str, where)] = [
                _attribute(child, "lo", float, where), _attribute(child, "hi", float, where)]
        else:
            key, attr = lists[tag.localname]
            data.setdefault(key, []).append(_attribute(child, attr, str, where))
    return data


def _attribute(el, name: str, cast, where: str):
    """Attribute ``name`` of a run-annotation element, cast, or SspError."""
    text = el.get(name)
    try:
        if text is None:
            raise ValueError(name)
        return cast(text)
    except ValueError:
        raise SspError(f"{where} line {el.sourceline}: <{etree.QName(el).localname}> needs "
                       f"the attribute {name} ({'a number' if cast is float else 'text'}), got "
                       f"{text!r}") from None


def _check_against_fmus(root, where: str, unpack_dir: Path) -> None:
    """Each connector and parameter names a variable of its component's FMU, with its
    causality (connectors) and type; each connection joins declared connectors."""
    system = root.find("ssd:System", NS)
    declared = {el.get("name"): _check_component(el, where, unpack_dir)
                for el in system.iterfind("ssd:Elements/ssd:Component", NS)}
    for i, c in enumerate(system.iterfind("ssd:Connections/ssd:Connection", NS)):
        for end in ("start", "end"):
            comp, port = c.get(f"{end}Element"), c.get(f"{end}Connector")
            at = f"{where} line {c.sourceline}: Connection {i}: {end}Element {comp!r}"
            if comp not in declared:
                raise SspError(f"{at} names no component; allowed: {sorted(declared)}")
            if port not in declared[comp]:
                raise SspError(f"{at} has no Connector {port!r}; allowed: the connectors it "
                               f"declares, {sorted(declared[comp])}")


def _check_component(el, where: str, unpack_dir: Path) -> set[str]:
    """The checks of :func:`_check_against_fmus` for one ssd:Component; returns the names
    of its connectors."""
    name, source = el.get("name"), el.get("source")
    try:
        variables = _variables(unpack_dir / source)
    except Exception as exc:
        raise SspError(f"{where}: Component {name!r}: {source} is not a readable FMU: {exc}") from None
    connectors = list(el.iterfind("ssd:Connectors/ssd:Connector", NS))
    for c in connectors:
        at = f"{where} line {c.sourceline}: Component {name!r}: Connector"
        v = _variable(variables, c.get("name"), at, source)
        kind = _typed(c)[0]
        if c.get("kind") != v.causality or kind not in (None, v.type):
            raise SspError(f"{at} {v.name!r} is {c.get('kind')} {kind or ''}; the FMU's "
                           f"variable is {v.causality} {v.type} (SSP 1.0: a connector has "
                           f"its variable's causality and type)")
    for p in el.iterfind(".//ssv:Parameter", NS):
        at = f"{where} line {p.sourceline}: Component {name!r}: Parameter"
        v = _variable(variables, p.get("name"), at, source)
        if _typed(p)[0] != v.type:
            raise SspError(f"{at} {v.name!r} is given as {_typed(p)[0]}; the FMU's variable "
                           f"is {v.type}")
    return {c.get("name") for c in connectors}


def _typed(el) -> tuple[str | None, object]:
    """(type name, element) of the type element of a connector or parameter (its first
    child element, if a type: Real, Integer, ..., Binary), else (None, None)."""
    first = next(el.iterchildren(etree.Element), None)
    kind = None if first is None else etree.QName(first).localname
    return (kind, first) if kind in _TYPES else (None, None)


def _variable(variables: dict, name: str, what: str, source: str):
    if name not in variables:
        raise SspError(f"{what} {name!r}: {source} has no variable {name!r}; it has "
                       f"{sorted(variables)}")
    return variables[name]


# --- the package in other masters -------------------------------------------------------

def simulate_ssp_libcosim(path, log_level: str = "WARNING"):
    """Run the package with libcosim's SSP loader and fixed-step (Jacobi) algorithm; the
    record on t_1 .. t_N (:func:`drillcosim.cosim.libcosim.simulate_libcosim`)."""
    from drillcosim.cosim.libcosim import simulate_libcosim

    with open_ssp(path) as system:
        return simulate_libcosim(system, log_level, package=path)


def simulate_ssp_fmpy(path):
    """Run the package with fmpy's SSP simulator (module doc: Jacobi, and what the runner
    adds); the outputs the package records on t_1 .. t_N, as a RunResult.  A failing
    component raises fmpy's exception (fmpy keeps no rows)."""
    from fmpy.ssp.simulation import simulate_ssp

    from drillcosim.cosim.master import init_numba_in_host
    from drillcosim.cosim.records import RunResult

    with open_ssp(path) as system:
        if system.algorithm != "jacobi":
            raise ValueError(f"{path}: fmpy's SSP simulator is Jacobi; set algorithm = "
                             f"'jacobi' to compare (got {system.algorithm!r})")
        names = [c.name for c in system.components]
        clash = [(a, b) for a in names for b in names if a != b and b.startswith(a)]
        if clash:   # fmpy gives a component every parameter whose name starts with its own
            raise ValueError(f"{path}: fmpy's SSP simulator cannot tell component {clash[0][0]!r} "
                             f"from {clash[0][1]!r} (one name starts the other); rename one")
        init_numba_in_host()
        h, n = system.macro_step, system.n_steps
        with _fmpy_completed():
            # stop half a step early: fmpy steps while its summed time is below stop_time
            rows = simulate_ssp(str(path), start_time=system.start_time,
                                stop_time=system.start_time + (n - 0.5) * h, step_size=h,
                                parameter_set=_fmpy_parameters(path))
    time = system.start_time + np.arange(1, n + 1) * h
    values = {".".join(ref): rows[".".join(ref)] for ref in system.outputs}
    return RunResult(time, values, metadata=dict(system=system.describe(), rows=n,
                                                 master="fmpy simulate_ssp (Jacobi)"))


def _fmpy_parameters(path):
    """The package's parameter bindings as read by fmpy's read_ssd, as the parameter_set of
    fmpy's simulator (names 'component.variable'; Booleans converted from their text)."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd

    values = [Parameter(name=f"{comp.name}.{p.name}", type=p.type,
                        value=_READ["Boolean"](p.value) if p.type == "Boolean" else p.value)
              for comp in find_components(read_ssd(str(path)).system)
              for binding in comp.parameterBindings for pset in binding.parameterValues
              for p in pset.parameters]
    return ParameterSet(name="bindings", parameters=values)


@contextlib.contextmanager
def _fmpy_completed():
    """fmpy's SSP simulator with String setting and the initial exchange (module doc), for
    the block only."""
    import fmpy.ssp.simulation as sim
    from fmpy.ssp.ssd import get_connections

    set_value, do_step = sim.set_value, sim.do_step
    pending = [True]

    def set_value_or_string(component, name, value):
        v = component.variables[name]
        if v.type == "String":
            component.fmu.setString([v.valueReference], [value])
        else:
            set_value(component, name, value)

    def do_step_from_initial_outputs(component, time, step_size):
        if pending:   # the first doStep of the run: exchange the outputs after initialization
            pending.clear()
            system = component.parent
            for element in system.elements:
                for connector in element.connectors:
                    if connector.kind == "output":
                        connector.value = sim.get_value(element, connector.name)
            for start, end in get_connections(system):
                end.value = start.value
        do_step(component, time, step_size)

    sim.set_value, sim.do_step = set_value_or_string, do_step_from_initial_outputs
    try:
        yield
    finally:
        sim.set_value, sim.do_step = set_value, do_step

"""Build the components' FMUs with pythonfmu and make them pass ``fmpy validate``.

:func:`build_fmu` builds one FMU from a slave script (a module defining one
:class:`drillcosim.fmus.common.fmi.SteppedSlave` subclass) and carries the project's ``fmus``
package in the FMU's resources, so the FMU runs from any folder with only numpy,
numba and friends installed.  :func:`build_all` builds the three components.

pythonfmu 0.7.0 output as built fails ``fmpy validate``; :func:`fix_model_description`
rewrites modelDescription.xml from the slave's declared variables:

1. ModelStructure/InitialUnknowns is missing.  Outputs have the default
   ``initial="calculated"`` and FMI 2.0 (sec. 2.2.8) requires each of them to be
   listed there; fmpy reports "ModelStructure/InitialUnknowns does not contain the
   expected set of variables".  One ``Unknown`` per output is added (no
   ``dependencies`` attribute: may depend on every parameter and input start).
2. ModelStructure/Outputs gets ``dependencies=""``: outputs change only in
   exitInitializationMode and doStep (see drillcosim.fmus.common.fmi), so no output depends
   directly on an input at the same communication point.  pythonfmu's bare
   ``Unknown`` claims dependence on every input, i.e. an algebraic loop for masters
   that check.
3. pythonfmu writes no units.  Each Real variable gets its ``unit`` attribute and
   ``UnitDefinitions`` defines every unit used, with its SI ``BaseUnit`` exponents
   (a unit that is used but not defined is a validation error).
4. pythonfmu writes Real start values with ``%.16g``, which does not round-trip
   every double (0.1 + 0.2 is written as 0.3); they are rewritten with ``repr``
   (shortest round-trip form), so tools that start from the XML get the same bits.

Other things pythonfmu leaves to the slave and that :class:`drillcosim.fmus.common.fmi.Var`
sets explicitly: ``variability`` (pythonfmu omits it, and the FMI default
"continuous" is illegal for parameters) and the unit in each description.  The
result is checked with ``fmpy.validation.validate_fmu``; a build with problems
raises :class:`BuildError`.

pythonfmu 0.7's C++ layer has two defects that the build works around with a
generated entry module ``<class>_fmu.py`` (the file named in slavemodule.txt):

- on each fmi2Instantiate it re-executes the slave file's source with the module
  globals, compiled under the bare module name instead of its path.  Module-level
  code that needs its own file breaks: ``numba.njit(cache=True)`` raises "no locator
  available for file", and the pending exception then corrupts the interpreter
  (segmentation faults).  The entry module therefore holds nothing but one import of
  the slave class; the kernels live in ordinary modules with real files.
- after that re-execution it calls Py_DECREF on the borrowed module dictionary
  (PyModule_GetDict), one reference per instantiation; the entry module takes one
  reference (Py_IncRef) each time it runs, so the count stays balanced.  Unbalanced,
  the second instance in a process crashes.  (A list holding the extra references
  would balance the count too, but then the garbage collector finds more internal
  references than the count says.)

Module names are unique per slave class: Python FMUs loaded into one process share
``sys.modules``, and the three real slaves are all ``slave.py``.
"""
from __future__ import annotations

import importlib.util
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from drillcosim.cosim import fmi_shim
from drillcosim.fmus.common.fmi import SteppedSlave, Var

FMUS_PACKAGE = Path(sys.modules[SteppedSlave.__module__].__file__).resolve().parents[1]
"""The components' package, ``drillcosim.fmus`` (the repository's fmus/ folder)."""
CARRIED_AS = "drillcosim.fmus"
"""Its import name inside an FMU: resources/drillcosim/fmus, with no drillcosim/__init__.py
(a namespace portion), so it never shadows an installed drillcosim."""
COMPONENTS = ("drillpipe", "bitrock", "bha_ast")
VARIANTS = ("drillpipe/lumped_slave.py", "bha_ast/lumped_slave.py")
"""Further slave scripts under fmus/: the lumped pipe and BHA of chapters 2 and 4."""

# SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) of the unit symbols in use.
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
_SYMBOLS = {
    "kg": (1, 0, 0, 0, 0, 0, 0, 0), "m": (0, 1, 0, 0, 0, 0, 0, 0), "s": (0, 0, 1, 0, 0, 0, 0, 0),
    "A": (0, 0, 0, 1, 0, 0, 0, 0), "K": (0, 0, 0, 0, 1, 0, 0, 0), "mol": (0, 0, 0, 0, 0, 1, 0, 0),
    "cd": (0, 0, 0, 0, 0, 0, 1, 0), "rad": (0, 0, 0, 0, 0, 0, 0, 1),
    "N": (1, 1, -2, 0, 0, 0, 0, 0), "Pa": (1, -1, -2, 0, 0, 0, 0, 0),
    "J": (1, 2, -2, 0, 0, 0, 0, 0), "W": (1, 2, -3, 0, 0, 0, 0, 0), "Hz": (0, 0, -1, 0, 0, 0, 0, 0),
}


class BuildError(RuntimeError):
    """An FMU could not be built or does not validate."""


def unit_exponents(unit: str) -> tuple[int, ...]:
    """SI base exponents of a unit written as in the parameter tables: symbols with
    optional integer powers, separated by spaces, one optional '/' (e.g. "N m s/rad",
    "kg m2", "m/s2", "1/s"; a bare "1" is the number one)."""
    num, _, den = unit.partition("/")
    if "/" in den:
        raise BuildError(f"unit {unit!r}: use at most one '/'")
    total = [0] * len(_BASE)
    for sign, part in ((1, num), (-1, den)):
        for token in part.split():
            if token == "1":
                continue
            symbol = token.rstrip("0123456789")
            power = int(token[len(symbol):] or 1)
            if symbol not in _SYMBOLS:
                raise BuildError(f"unit {unit!r}: unknown symbol {symbol!r}; "
                                 f"known: {sorted(_SYMBOLS)}")
            for i, e in enumerate(_SYMBOLS[symbol]):
                total[i] += sign * power * e
    return tuple(total)


def _slave_class(script: Path, dotted: str | None) -> type[SteppedSlave]:
    """The one slave class of the script: imported by its dotted name if it lies in a
    carried package (numba caches are keyed by module), else under a private name."""
    if dotted:
        module = importlib.import_module(dotted)
    else:
        spec = importlib.util.spec_from_file_location(f"_drillcosim_build_{script.stem}", script)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    classes = [c for c in vars(module).values() if isinstance(c, type)
               and issubclass(c, SteppedSlave) and c is not SteppedSlave
               and c.__module__ == module.__name__]
    if len(classes) != 1:
        raise BuildError(f"{script}: expected one SteppedSlave subclass, found "
                         f"{[c.__name__ for c in classes]}")
    return classes[0]


def fix_model_description(xml: bytes, variables: tuple[Var, ...]) -> bytes:
    """Apply fixes 1-4 of the module docstring to pythonfmu's modelDescription.xml."""
    root = ET.fromstring(xml)
    by_name = {v.name: v for v in variables}
    scalars = root.find("ModelVariables").findall("ScalarVariable")
    units = []
    for sv in scalars:
        v = by_name[sv.get("name")]
        real = sv.find("Real")
        if real is None:
            continue
        if v.unit_attr:
            real.set("unit", v.unit_attr)
            if v.unit_attr not in units:
                units.append(v.unit_attr)
        if real.get("start") is not None:
            real.set("start", repr(float(v.start)))
    if units:
        definitions = ET.Element("UnitDefinitions")
        for unit in units:
            exps = dict(zip(_BASE, unit_exponents(unit)))
            ET.SubElement(ET.SubElement(definitions, "Unit", name=unit), "BaseUnit",
                          {k: str(e) for k, e in exps.items() if e})
        root.insert(list(root).index(root.find("CoSimulation")) + 1, definitions)
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    out_index = [str(i + 1) for i, sv in enumerate(scalars) if sv.get("causality") == "output"]
    if out_index:
        outputs = ET.SubElement(structure, "Outputs")
        initial = ET.SubElement(structure, "InitialUnknowns")
        for i in out_index:
            ET.SubElement(outputs, "Unknown", index=i, dependencies="")
            ET.SubElement(initial, "Unknown", index=i)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _rewrite_model_description(fmu: Path, variables: tuple[Var, ...]) -> None:
    tmp = fmu.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = fix_model_description(data, variables)
            dst.writestr(item, data)
    tmp.replace(fmu)


_ENTRY = '''"""pythonfmu entry point of {ident}.fmu, generated by drillcosim.cosim.build."""
# pythonfmu 0.7 re-executes this file on each fmi2Instantiate and then releases one
# reference to this module's globals that it never took; take it here, as a bare count
# (a container holding the extra references would mislead the garbage collector).
import ctypes
ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))
from {module} import {ident}
'''


def build_fmu(slave_script, dest_dir, project_files=(FMUS_PACKAGE,)) -> Path:
    """Build ``<SlaveClass>.fmu`` in ``dest_dir`` from ``slave_script``; return its path.

    ``project_files`` (files or package folders, default the components' package,
    carried as :data:`CARRIED_AS`) are copied into the FMU's resources without caches.
    A script inside that package is imported from there; any other script is carried as
    ``<class>_model.py``.  The FMU is post-processed (module docstring), gets the linux64
    front that answers fmi2Error (:func:`drillcosim.cosim.fmi_shim.install`) and must
    pass ``fmpy validate``.
    """
    from fmpy.validation import validate_fmu
    from pythonfmu.builder import FmuBuilder

    script = Path(slave_script).resolve()
    dest_dir = Path(dest_dir)
    dest_dir.mkdir(parents=True, exist_ok=True)
    project_files = [Path(p).resolve() for p in project_files]
    dotted = None
    if script.is_relative_to(FMUS_PACKAGE) and FMUS_PACKAGE in project_files:
        dotted = ".".join((CARRIED_AS, *script.relative_to(FMUS_PACKAGE).with_suffix("").parts))
    cls = _slave_class(script, dotted)
    ident = cls.__name__
    with tempfile.TemporaryDirectory(prefix="drillcosim_build_") as tmp:
        stage = Path(tmp)
        staged, module = _stage(stage, project_files, script, dotted, ident)
        entry = stage / f"{ident.lower()}_fmu.py"
        entry.write_text(_ENTRY.format(ident=ident, module=module))
        try:
            fmu = Path(FmuBuilder.build_FMU(entry, dest=dest_dir, project_files=staged,
                                            **cls.model_options))
        finally:
            for name in [entry.stem] + ([] if dotted else [module]):
                sys.modules.pop(name, None)   # a rebuild in this process must not see stale code
            while str(stage) in sys.path:
                sys.path.remove(str(stage))
    _rewrite_model_description(fmu, cls.variables)
    try:
        fmi_shim.install(fmu, ident)
    except fmi_shim.ShimError as exc:
        raise BuildError(str(exc)) from None
    problems = validate_fmu(str(fmu))
    if problems:
        raise BuildError(f"{fmu} does not validate:\n" + "\n".join(problems))
    return fmu


def _stage(stage: Path, project_files: list[Path], script: Path, dotted: str | None,
           ident: str) -> tuple[list[Path], str]:
    """Copy the project files (the components' package as :data:`CARRIED_AS`) and, for a
    script outside it, the script as ``<class>_model.py`` into ``stage``; returns the
    staged top-level items and the module the entry imports the slave class from."""
    staged = []
    for item in project_files:
        top = target = stage / "project" / item.name
        if item == FMUS_PACKAGE:
            top = stage / "project" / CARRIED_AS.split(".")[0]
            target = top.joinpath(*CARRIED_AS.split(".")[1:])
        if item.is_dir():
            shutil.copytree(item, target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(item, target)
        staged.append(top)
    if dotted:
        return staged, dotted
    module = f"{ident.lower()}_model"
    staged.append(stage / f"{module}.py")   # beside the entry module, importable at build time
    shutil.copy2(script, staged[-1])
    return staged, module


def build_all(dest_dir, components=COMPONENTS, variants=VARIANTS) -> list[Path]:
    """Build the components' FMUs from ``fmus/<name>/slave.py`` and the variants' from
    ``fmus/<variant>`` into ``dest_dir``."""
    missing = [c for c in components if not (FMUS_PACKAGE / c / "slave.py").is_file()]
    missing += [v for v in variants if not (FMUS_PACKAGE / v).is_file()]
    if missing:
        raise BuildError(f"no slave script for {missing} (expected fmus/<name>/slave.py)")
    scripts = [FMUS_PACKAGE / c / "slave.py" for c in components]
    return [build_fmu(p, dest_dir) for p in scripts + [FMUS_PACKAGE / v for v in variants]]

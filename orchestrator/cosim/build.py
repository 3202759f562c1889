"""Build the components' FMUs with pythonfmu and make them pass ``fmpy validate``.

:func:`build_fmu` builds one FMU from a slave script (a module defining one
:class:`drillcosim.fmus.common.fmi.SteppedSlave` subclass); :func:`build_all` builds the
components'.  Each FMU is self-contained: it carries its own copy of the components'
package, with the pythonfmu runtime, under a name no other build uses
(:func:`carried_name`), so any number of project FMUs, of any versions, load in one
Python process in any order, with or without drillcosim installed, and a host that
deletes one FMU's extraction folder does not break the next.  The host Python needs only
the packages the component imports (:func:`requirements`: numpy, numba, and scipy for
the bit-rock), written to resources/requirements.txt and checked on every
instantiation (:mod:`drillcosim.fmus.common.host`).

pythonfmu 0.7.0 output as built fails ``fmpy validate``; :func:`fix_model_description`
rewrites modelDescription.xml from the slave's declared variables:

1. ModelStructure/InitialUnknowns is missing.  Outputs have the default
   ``initial="calculated"`` and FMI 2.0 (sec. 2.2.8) requires each of them to be
   listed there; fmpy reports "ModelStructure/InitialUnknowns does not contain the
   expected set of variables".  One ``Unknown`` per output is added (no
   ``dependencies`` attribute: may depend on every parameter and input start).
2. ModelStructure/Outputs gets ``dependencies=""``: outputs change only in
   initialization mode and doStep (see drillcosim.fmus.common.fmi), so no output depends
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
  (segmentation faults).  The entry module therefore holds nothing but the host check
  and one import of the slave class; the kernels live in ordinary modules with real files.
- after that re-execution it calls Py_DECREF on the borrowed module dictionary
  (PyModule_GetDict), one reference per instantiation; the entry module takes one
  reference (Py_IncRef) each time it runs, so the count stays balanced.  Unbalanced,
  the second instance in a process crashes.  (A list holding the extra references
  would balance the count too, but then the garbage collector finds more internal
  references than the count says.)
"""
from __future__ import annotations

import ast
import hashlib
import importlib.util
import json
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from drillcosim.cosim import fmi_shim
from drillcosim.fmus.common.fmi import Fmi2Slave, SteppedSlave, Var
from drillcosim.fmus.common.host import REQUIREMENTS_FILE

FMUS_PACKAGE = Path(sys.modules[SteppedSlave.__module__].__file__).resolve().parents[1]
"""The components' package, ``drillcosim.fmus`` (the repository's fmus/ folder)."""
PYTHONFMU_DIR = Path(sys.modules[Fmi2Slave.__module__].__file__).resolve().parent
PYTHONFMU_RUNTIME = ("fmi2slave", "enums", "variables", "logmsg", "default_experiment", "_version")
"""pythonfmu's modules that the slave base class needs; carried in each FMU's package."""
MINIMUM_VERSIONS = {"numpy": "1.26", "numba": "0.59", "scipy": "1.11"}
"""The lowest versions of the packages a component may import: pyproject.toml's
dependencies (tests/fmi/test_fmu_host.py checks that they agree)."""
PYTHON_MINIMUM = "3.11"
"""pyproject.toml's requires-python."""
MANIFEST = "drillcosim_fmu.json"
"""resources/<MANIFEST>: the slave class, its module in the components' package (null for a
script from elsewhere), the carried package's name, the host requirements and the inputs
the slave declares required (Var.required: no meaningful start value; a system must
connect or set them, drillcosim.cosim.system)."""
COMPONENTS = ("drillpipe", "bitrock", "bha_ast", "rig")
VARIANTS = ("drillpipe/lumped_slave.py", "bha_ast/lumped_slave.py", "rig/drawworks_slave.py")
"""Further slave scripts under fmus/: the lumped pipe and BHA of chapters 2 and 4, the
drawworks' auto-driller (fmus/rig/slave.py is the top drive)."""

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


def _rewrite(fmu: Path, variables: tuple[Var, ...], runtime_at: str) -> None:
    """Fix the model description (:func:`fix_model_description`) and add pythonfmu's runtime
    to the carried package at ``resources/<runtime_at>/_pythonfmu``.  It is added here, after
    pythonfmu's builder has imported the slave: the builder looks for a subclass of its own
    Fmi2Slave, so at build time the carried package must use the installed pythonfmu."""
    tmp = fmu.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = fix_model_description(data, variables)
            dst.writestr(item, data)
        for name, data in _runtime_files().items():
            dst.writestr(f"resources/{runtime_at}/_pythonfmu/{name}", data)
    tmp.replace(fmu)


def _runtime_files() -> dict[str, bytes]:
    """The carried pythonfmu runtime: file name -> contents."""
    files = {"__init__.py": _RUNTIME_INIT.encode()}
    files.update({f"{n}.py": (PYTHONFMU_DIR / f"{n}.py").read_bytes() for n in PYTHONFMU_RUNTIME})
    return files


_ENTRY = '''"""pythonfmu entry point of {ident}.fmu, generated by drillcosim.cosim.build."""
# pythonfmu 0.7 re-executes this file on each fmi2Instantiate and then releases one
# reference to this module's globals that it never took; take it here, as a bare count
# (a container holding the extra references would mislead the garbage collector).
import ctypes
ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))
import {host}
{host}.require("{ident}.fmu")   # the host Python's packages (resources/requirements.txt)
from {module} import {ident}
'''

_RUNTIME_INIT = '''"""The pythonfmu runtime (MIT License, NTNU and Safran SA) this FMU was built with: the
slave base class and what it imports, carried so that the FMU needs no pythonfmu in its
host and uses the runtime its binary was built for, whatever another FMU brought."""
'''


def build_fmu(slave_script, dest_dir) -> Path:
    """Build ``<SlaveClass>.fmu`` in ``dest_dir`` from ``slave_script``; return its path.

    A script of the components' package (fmus/) is imported from the FMU's own copy of
    the package, carried under :func:`carried_name`; any other script is carried as
    ``<class>_model.py`` beside the package as the namespace portion drillcosim/fmus
    (it imports the plumbing as ``drillcosim.fmus``, which an installed drillcosim
    shadows).  The FMU carries the host check (:mod:`drillcosim.fmus.common.host`) with
    its requirements (:func:`requirements`) and :data:`MANIFEST`, is post-processed
    (module docstring), gets the linux64 front that answers fmi2Error
    (:func:`drillcosim.cosim.fmi_shim.install`) and must pass ``fmpy validate``.
    """
    from fmpy.validation import validate_fmu
    from pythonfmu.builder import FmuBuilder

    script = Path(slave_script).resolve()
    dest_dir = Path(dest_dir)
    dest_dir.mkdir(parents=True, exist_ok=True)
    inside = script.is_relative_to(FMUS_PACKAGE)
    module = ".".join(script.relative_to(FMUS_PACKAGE).with_suffix("").parts) if inside else None
    cls = _slave_class(script, f"drillcosim.fmus.{module}" if inside else None)
    ident = cls.__name__
    requires = requirements(script)
    with tempfile.TemporaryDirectory(prefix="drillcosim_build_") as tmp:
        stage = Path(tmp)
        staged, entry_import, carried = _stage(stage, script, ident, module)
        (stage / REQUIREMENTS_FILE).write_text("\n".join(requires) + "\n")
        (stage / MANIFEST).write_text(json.dumps({
            "class": ident, "module": module, "package": carried,
            "requires": [r for r in requires if not r.startswith("#")],
            "required_inputs": [v.name for v in cls.variables if v.required]}, indent=1) + "\n")
        staged += [stage / REQUIREMENTS_FILE, stage / MANIFEST]
        entry = stage / f"{carried}_fmu.py"
        entry.write_text(_ENTRY.format(ident=ident, module=entry_import, host=f"{carried}_host"))
        # The builder imports the entry from the stage; the same FMU run in this process
        # has the carried modules loaded from its resources (with its own pythonfmu
        # runtime, which the builder does not recognize): set them aside meanwhile.
        loaded = _take_modules(carried, entry_import)
        try:
            fmu = Path(FmuBuilder.build_FMU(entry, dest=dest_dir, project_files=staged,
                                            **cls.model_options))
        finally:
            _take_modules(carried, entry_import)   # the build's imports: not for later runs
            sys.modules.update(loaded)
            while str(stage) in sys.path:
                sys.path.remove(str(stage))
    _rewrite(fmu, cls.variables, carried if module is not None else "drillcosim/fmus")
    try:
        fmi_shim.install(fmu, ident)
    except fmi_shim.ShimError as exc:
        raise BuildError(str(exc)) from None
    problems = validate_fmu(str(fmu))
    if problems:
        raise BuildError(f"{fmu} does not validate:\n" + "\n".join(problems))
    return fmu


def _take_modules(carried: str, entry_import: str) -> dict:
    """Remove from sys.modules and return the modules of a carried package (its entry and
    host check included) or the entry's import."""
    names = [n for n in sys.modules if n.startswith(carried) or n == entry_import]
    return {n: sys.modules.pop(n) for n in names}


def carried_name(ident: str, tree: Path) -> str:
    """The import name of the copy an FMU carries: ``drillcosim_<class>_<digest>``, the digest
    a SHA-256 of every file of ``tree`` and of the carried pythonfmu runtime (paths and
    contents).  Two FMUs share it only if
    they are the same slave built from the same code: Python FMUs in one process share
    ``sys.modules``, so a common name would give an FMU another build's modules, or a
    package whose extraction folder its host has deleted."""
    digest = hashlib.sha256(ident.encode())
    files = {p.relative_to(tree).as_posix(): p.read_bytes() for p in tree.rglob("*") if p.is_file()}
    files.update({f"_pythonfmu/{n}": data for n, data in _runtime_files().items()})
    for name in sorted(files):
        digest.update(name.encode() + b"\0" + files[name])
    return f"drillcosim_{ident.lower()}_{digest.hexdigest()[:16]}"


def _stage(stage: Path, script: Path, ident: str, module: str | None) -> tuple[list[Path], str, str]:
    """Copy into ``stage`` the components' package with pythonfmu's runtime (under the
    carried name for a script of the package, else as drillcosim/fmus beside
    ``<class>_model.py``) and the host check; returns the staged top-level items, the
    module the entry imports the slave class from and the carried name."""
    package = stage / "package"
    shutil.copytree(FMUS_PACKAGE, package, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    if module is None:
        shutil.copy2(script, package / f"{ident.lower()}_model.py")   # counted in the digest
    carried = carried_name(ident, package)
    host = stage / f"{carried}_host.py"
    shutil.copy2(FMUS_PACKAGE / "common" / "host.py", host)
    if module is not None:
        package.rename(stage / carried)
        return [stage / carried, host], f"{carried}.{module}", carried
    model = stage / f"{ident.lower()}_model.py"   # beside the entry module: importable at build
    (package / model.name).rename(model)
    (stage / "drillcosim").mkdir()
    package.rename(stage / "drillcosim" / "fmus")
    return [stage / "drillcosim", host, model], model.stem, carried


def requirements(script: Path) -> list[str]:
    """The host requirements of a slave script: ``# python>=X.Y`` and ``name>=version`` for
    each package outside the standard library that it and the components' modules it
    imports import (:func:`third_party_imports`), versions from :data:`MINIMUM_VERSIONS`."""
    found = third_party_imports(script)
    unknown = sorted(found - set(MINIMUM_VERSIONS))
    if unknown:
        raise BuildError(f"{script} imports {unknown}, which an FMU does not carry and "
                         f"MINIMUM_VERSIONS does not list; add them there (and to pyproject.toml)")
    return [f"# python>={PYTHON_MINIMUM}"] + [f"{n}>={MINIMUM_VERSIONS[n]}" for n in sorted(found)]


def third_party_imports(script: Path) -> set[str]:
    """Top-level names of the packages outside the standard library imported by ``script``
    and, transitively, by the modules of the components' package it imports (relatively or
    as ``drillcosim.fmus.*``); pythonfmu, which an FMU carries, is left out."""
    seen, todo, found = set(), [Path(script).resolve()], set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                imports = [(0, alias.name, ()) for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                imports = [(node.level, node.module or "", tuple(a.name for a in node.names))]
            else:
                continue
            for level, name, names in imports:
                base = _in_package(path, level, name)
                if base is None:
                    top = name.split(".")[0]
                    if top not in sys.stdlib_module_names and top not in ("pythonfmu", "__future__"):
                        found.add(top)
                    continue
                todo += [f for part in ("", *names) for f in
                         (base / part / "__init__.py", (base / part).with_suffix(".py"))
                         if f.is_file()]
    return found


def _in_package(path: Path, level: int, name: str) -> Path | None:
    """The file-system path (without suffix) of an import inside the components' package,
    or None for any other import."""
    parts = name.split(".") if name else []
    if level:
        return path.parents[level - 1].joinpath(*parts)
    if parts[:2] == ["drillcosim", "fmus"]:
        return FMUS_PACKAGE.joinpath(*parts[2:])
    return None


def build_all(dest_dir, components=COMPONENTS, variants=VARIANTS) -> list[Path]:
    """Build the components' FMUs from ``fmus/<name>/slave.py`` and the variants' from
    ``fmus/<variant>`` into ``dest_dir``."""
    missing = [c for c in components if not (FMUS_PACKAGE / c / "slave.py").is_file()]
    missing += [v for v in variants if not (FMUS_PACKAGE / v).is_file()]
    if missing:
        raise BuildError(f"no slave script for {missing} (expected fmus/<name>/slave.py)")
    scripts = [FMUS_PACKAGE / c / "slave.py" for c in components]
    return [build_fmu(p, dest_dir) for p in scripts + [FMUS_PACKAGE / v for v in variants]]

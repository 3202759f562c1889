"""What an FMU needs from the Python that hosts it, checked before the FMU imports anything.

A project FMU runs in its host's Python interpreter (pythonfmu), so the packages its
code imports (numpy, numba and, for the bit-rock, scipy) must be installed there.  The
build (drillcosim.cosim.build) finds them from the component's imports, writes them to
the FMU's ``resources/requirements.txt`` in pip's format (``name>=version``, one per
line; the Python version as the comment ``# python>=3.11``) and carries this module
beside the entry module, which calls :func:`require` on every fmi2Instantiate.  A
missing or too old package then fails the instantiation with one message naming each
package and the version it needs, instead of an ImportError from deep inside the
component.  This module imports only the standard library: it must run where nothing
else does.
"""
from __future__ import annotations

import importlib
import os
import re
import sys

REQUIREMENTS_FILE = "requirements.txt"
_SPEC = re.compile(r"^\s*([A-Za-z0-9_.-]+)\s*>=\s*([0-9][0-9.]*)\s*$")
_PYTHON = re.compile(r"^#\s*python\s*>=\s*([0-9][0-9.]*)\s*$")


def version_tuple(text: str) -> tuple[int, ...]:
    """The leading release numbers of a version string: "1.26.4" -> (1, 26, 4),
    "2.1.0rc1" -> (2, 1, 0)."""
    found = re.match(r"\d+(?:\.\d+)*", text.strip())
    return tuple(int(x) for x in found.group(0).split(".")) if found else ()


def read_requirements(text: str) -> tuple[str | None, list[tuple[str, str]]]:
    """(minimum Python version or None, [(package, minimum version), ...]) of a
    requirements file in the format of the module docstring."""
    python, packages = None, []
    for line in text.splitlines():
        if found := _PYTHON.match(line):
            python = found.group(1)
        elif found := _SPEC.match(line):
            packages.append((found.group(1), found.group(2)))
    return python, packages


def missing(python: str | None, packages: list[tuple[str, str]]) -> list[str]:
    """One entry per requirement this interpreter does not meet, e.g.
    "scipy>=1.11 (not installed)" or "numpy>=1.26 (installed: 1.24.0)"."""
    problems = []
    if python and sys.version_info[:3] < version_tuple(python):
        problems.append(f"python>={python} (running: {sys.version.split()[0]})")
    for name, minimum in packages:
        try:
            version = getattr(importlib.import_module(name), "__version__", "")
        except ImportError:
            problems.append(f"{name}>={minimum} (not installed)")
            continue
        if version_tuple(version) < version_tuple(minimum):
            problems.append(f"{name}>={minimum} (installed: {version or 'unknown version'})")
    return problems


def _load(folder: str) -> tuple[str | None, list[tuple[str, str]]]:
    path = os.path.join(folder, REQUIREMENTS_FILE)
    if not os.path.isfile(path):   # the source tree: nothing carried, nothing to check
        return None, []
    with open(path, encoding="utf-8") as file:
        return read_requirements(file.read())


# Read once, at import: the extraction folder this module came from may be deleted later
# while the module stays loaded (a host that loads the FMU again re-runs only require).
_REQUIRED = _load(os.path.dirname(os.path.abspath(__file__)))


def require(fmu: str) -> None:
    """Raise ImportError naming every unmet requirement of ``fmu`` (its file name), with
    the pip command that installs them; nothing if all are met."""
    problems = missing(*_REQUIRED)
    if problems:
        specs = " ".join(f"'{p.split()[0]}'" for p in problems if not p.startswith("python"))
        fix = f"; install with: pip install {specs}" if specs else ""
        raise ImportError(f"{fmu} cannot run in this Python ({sys.executable}): it needs "
                          f"{', '.join(problems)}{fix}")

"""The tree is the architecture: component packages import only themselves and the shared
plumbing, and the installed package list names every package folder.

fmus/<component>/ may import its own modules and fmus/common/ (relatively, so the copy an
FMU carries works under any package name); fmus/common/ imports no component; nothing
imports the repository folders by their folder names (``fmus``, ``orchestrator``): installed,
they are ``drillcosim.fmus`` and ``drillcosim``.
"""
import ast
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FMUS = REPO / "fmus"
COMPONENTS = sorted(p.name for p in FMUS.iterdir() if (p / "__init__.py").is_file())


def _imports(path: Path):
    """(level, module) of every import in the file; ``import a.b`` gives (0, "a.b")."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield 0, alias.name
        elif isinstance(node, ast.ImportFrom):
            yield node.level, node.module or ""


def _target(path: Path, level: int, module: str) -> str:
    """The imported module as a dotted name under the repository (``fmus.common.fmi``), or
    the absolute name for imports that are not relative."""
    if level == 0:
        return module
    base = path.relative_to(REPO).with_suffix("").parts[:-level]
    return ".".join(base + ((module,) if module else ()))


def _sources(folder: Path):
    return sorted(p for p in folder.rglob("*.py") if "__pycache__" not in p.parts)


@pytest.mark.parametrize("component", COMPONENTS)
def test_component_imports_stay_inside_its_boundary(component):
    allowed = {component} if component == "common" else {component, "common"}
    allowed.add("_pythonfmu")   # the pythonfmu runtime an FMU carries (drillcosim.cosim.build)
    bad = []
    for path in _sources(FMUS / component):
        for level, module in _imports(path):
            name = _target(path, level, module)
            if level == 0:
                root = name.split(".")[0]
                if root in ("fmus", "orchestrator", "drillcosim"):
                    bad.append(f"{path.relative_to(REPO)}: import {name} (use a relative import)")
                continue
            parts = name.split(".")
            if parts[0] != "fmus" or len(parts) < 2 or parts[1] not in allowed:
                bad.append(f"{path.relative_to(REPO)}: imports {name}")
    assert not bad, "imports across the component boundary:\n" + "\n".join(bad)


def test_nothing_imports_the_repository_folders_by_name():
    bad = []
    for folder in ("orchestrator", "tests", "bench"):
        for path in _sources(REPO / folder):
            for level, module in _imports(path):
                if level == 0 and module.split(".")[0] in ("fmus", "orchestrator"):
                    bad.append(f"{path.relative_to(REPO)}: import {module}")
    assert not bad, "\n".join(bad)


def test_the_installed_package_list_names_every_package_folder():
    setuptools = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    mapping = setuptools["package-dir"]
    assert mapping == {"drillcosim": "orchestrator", "drillcosim.fmus": "fmus"}
    found = set()
    for name, folder in mapping.items():
        for init in (REPO / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(REPO / folder).parts
            dotted = ".".join((name, *rel))
            if not any(dotted.startswith(other + ".") or dotted == other
                       for other in mapping if other != name and len(other) > len(name)):
                found.add(dotted)
    assert found == set(setuptools["packages"])

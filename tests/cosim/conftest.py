from pathlib import Path

import pytest

from drillcosim.cosim.build import build_all, build_fmu

TOYS = Path(__file__).parents[1] / "fmi"


@pytest.fixture(scope="session")
def drill_fmus(tmp_path_factory):
    """The component FMUs, built once per session (build_all validates them)."""
    out = tmp_path_factory.mktemp("cosim_fmus")
    build_all(out)
    return out


@pytest.fixture(scope="session")
def toy_fmus(tmp_path_factory):
    """The toy FMUs of tests/fmi: {"toy_mass": .../ToyMass.fmu, ...}."""
    out = tmp_path_factory.mktemp("cosim_toys")
    return {name: build_fmu(TOYS / f"{name}.py", out)
            for name in ("toy_mass", "toy_spring", "toy_fail")}

"""Build the toy FMUs of the FMI tests (each build takes well under a second)."""
from pathlib import Path

from drillcosim.cosim.build import build_fmu

HERE = Path(__file__).parent
TOYS = ("toy_mass", "toy_spring", "toy_fail")


def build_toys(dest) -> dict[str, Path]:
    """{"toy_mass": .../ToyMass.fmu, ...} built into ``dest``."""
    return {name: build_fmu(HERE / f"{name}.py", dest) for name in TOYS}

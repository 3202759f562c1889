from pathlib import Path

import pytest

from drillcosim.cosim.build import build_all, build_fmu


@pytest.fixture(scope="session")
def rig_fmus(tmp_path_factory):
    """The component FMUs (the rig's included) and the test's harmonic source, built once."""
    out = tmp_path_factory.mktemp("rig_fmus")
    build_all(out)
    build_fmu(Path(__file__).parent / "harmonic_source.py", out)
    return out

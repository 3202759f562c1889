import pytest

from drillcosim.cosim.build import build_all


@pytest.fixture(scope="session")
def drill_fmus(tmp_path_factory):
    """The three component FMUs, built once per session (build_all validates them)."""
    out = tmp_path_factory.mktemp("drill_fmus")
    build_all(out)
    return out

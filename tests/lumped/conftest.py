import pytest

from drillcosim.cosim.build import build_all


@pytest.fixture(scope="session")
def lumped_fmus(tmp_path_factory):
    """BitRock.fmu and the lumped pipe and BHA variants, built once per session."""
    out = tmp_path_factory.mktemp("lumped_fmus")
    build_all(out, components=("bitrock",))
    return out

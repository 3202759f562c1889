import pytest
from fmpy import extract

from drillcosim.cosim.build import build_all
from toys import build_toys


@pytest.fixture(scope="session")
def toy_fmus(tmp_path_factory):
    return build_toys(tmp_path_factory.mktemp("toy_fmus"))


@pytest.fixture(scope="session")
def project_fmus(tmp_path_factory):
    """{model name: (fmu path, extraction folder)} of the five project FMUs, built once."""
    fmus = build_all(tmp_path_factory.mktemp("project_fmus"))
    return {p.stem: (str(p), extract(str(p))) for p in fmus}

import pytest

from toys import build_toys


@pytest.fixture(scope="session")
def toy_fmus(tmp_path_factory):
    return build_toys(tmp_path_factory.mktemp("toy_fmus"))

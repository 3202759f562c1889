"""The study shared by the execution tests: 24 chapter-5 runs, and its LocalCluster result."""
import pytest
from dask.distributed import Client, LocalCluster

from drillcosim.studies.runner import run_study
from drillcosim.studies.store import Store

# 24 chapter-5 runs of 80 s (~0.06 s each): long enough to kill the study mid-way.
TOML = """
name = "resume"
family = "chapter5"
kpis = ["rop", "efficiency", "contact_ratio", "toi_ratio", "stick_fraction"]
[fixed]
H_0 = 56.6e3
[grid.product]
model = ["BM", "AST"]
rpm = [60.0, 120.0]
[[grid.zip]]
L = [700.0, 1000.0, 1500.0]
rock = [120e6, 90e6, 72e6]
[[grid.zip]]
"bha.K_b" = [1522.5e3, 1979.2e3]
"tag.design" = ["standard", "stiff"]
[series]
every = 0.05
where = [{ L = 700.0, rpm = 60.0 }]
"""
COLUMNS = ["key", "status", "valid", "bounce_steps", "rop", "efficiency", "contact_ratio",
           "toi_ratio", "stick_fraction", "params"]


@pytest.fixture(scope="session")
def spec_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "resume.toml"
    path.write_text(TOML)
    return path


@pytest.fixture(scope="session")
def spec(spec_file):
    from drillcosim.studies.spec import load_spec
    return load_spec(spec_file)


def _run_with(spec, store, n_workers):
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        return run_study(spec, store, client=client, progress=False)


@pytest.fixture(scope="session")
def reference(spec, tmp_path_factory):
    store = tmp_path_factory.mktemp("ref")
    counts = _run_with(spec, store, 2)
    assert counts["ran"] == counts["total"] == 24
    return _table(store)


def _table(store):
    return Store(store).read_runs()[COLUMNS].sort_values("key", ignore_index=True)


@pytest.fixture(scope="session")
def table():
    """The compared columns of a store's runs, sorted by key."""
    return _table

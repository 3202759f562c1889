"""Wall time of the chapter-5 AST tuning study (4 x 4 K_b x beta over 3 L x 3 rocks =
144 runs of 80 s) on a LocalCluster of 1 and of 2 workers, and the speed-up.

Each cluster is started and its workers warmed up (kernels loaded from numba's cache)
before the clock starts; the time covers submitting, running and storing every run.
Targets: at most 120 s, speed-up from 1 to 2 workers >= 1.7.
"""
import tempfile
import time

from dask.distributed import Client, LocalCluster

from drillcosim.studies.builtin import builtin_spec
from drillcosim.studies.runner import execute, run_study
from drillcosim.studies.store import Store


def timed(spec, n_workers: int) -> tuple[float, Store]:
    warm = spec.tasks()[0]
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        client.run(execute, warm)                       # every worker compiles / loads
        store = tempfile.mkdtemp(prefix=f"bench_studies_{n_workers}w_")
        t0 = time.perf_counter()
        counts = run_study(spec, store, client=client, progress=False)
        wall = time.perf_counter() - t0
    assert counts["ran"] == counts["total"] == 144, counts
    return wall, Store(store)


def main():
    spec = builtin_spec("ch5_tuning")
    t1, s1 = timed(spec, 1)
    t2, s2 = timed(spec, 2)
    same = s1.read_runs().drop(columns=["wall_s"]).sort_values("key", ignore_index=True).equals(
        s2.read_runs().drop(columns=["wall_s"]).sort_values("key", ignore_index=True))
    print(f"ch5_tuning, 144 runs: 1 worker {t1:.1f} s, 2 workers {t2:.1f} s "
          f"(target <= 120 s); speed-up {t1 / t2:.2f} (target >= 1.7); "
          f"identical results: {same}")


if __name__ == "__main__":
    main()

"""A study on a real Dask cluster (``dask scheduler`` and two ``dask worker`` processes on
127.0.0.1), a worker killed mid-study, the exit status of a study whose runs fail, and a
shutdown that logs nothing about the connections it closes.

Every process started here is in its own session and is ended by its process group with
bounded waits, so nothing outlives the module and nothing hangs.
"""
import io
import logging
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from drillcosim.studies.runner import _quiet_closed_comms
from drillcosim.studies.store import Store


DASK = str(Path(sys.executable).with_name("dask"))
CLI = [sys.executable, "-m", "drillcosim.app.cli", "study"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(cmd, log):
    return subprocess.Popen(cmd, start_new_session=True, stdout=log, stderr=subprocess.STDOUT)


def _stop(proc, timeout=10.0):
    """SIGTERM to the process group, SIGKILL if it is still there after ``timeout``."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout)


@pytest.fixture
def cluster(tmp_path):
    """(scheduler address, worker processes): a scheduler and two single-threaded workers."""
    from dask.distributed import Client

    address = f"tcp://127.0.0.1:{_free_port()}"
    log = open(tmp_path / "cluster.log", "w")
    procs = [_start([DASK, "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                     "--dashboard-address", "127.0.0.1:0"], log)]
    workers = [_start([DASK, "worker", address, "--nthreads", "1", "--host", "127.0.0.1",
                       "--no-nanny", "--dashboard-address", "127.0.0.1:0",
                       "--name", f"w{i}"], log) for i in range(2)]
    procs += workers
    try:
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        yield address, workers
    finally:
        for p in reversed(procs):
            _stop(p)
        log.close()


def test_real_cluster_gives_the_local_cluster_results_and_exits_quietly(
        cluster, spec_file, reference, table, tmp_path):
    address, _ = cluster
    store = tmp_path / "store"
    done = subprocess.run(CLI + [str(spec_file), "--store", str(store), "--scheduler", address,
                                 "--quiet"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "CommClosedError" not in done.stderr, done.stderr
    assert "24 run now, 0 failed" in done.stdout, done.stdout
    pd.testing.assert_frame_equal(table(store), reference, check_exact=True)


def test_worker_killed_mid_study_every_run_stored_once(cluster, spec_file, reference,
                                                        table, tmp_path):
    address, workers = cluster
    store = tmp_path / "store"
    proc = subprocess.Popen(CLI + [str(spec_file), "--store", str(store), "--scheduler",
                                   address, "--quiet"], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    runs = store / "runs"
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and proc.poll() is None:
            if runs.exists() and len(list(runs.glob("*.parquet"))) >= 4:
                break
            time.sleep(0.005)
        os.killpg(workers[0].pid, signal.SIGKILL)         # one worker dies with its task
        n_killed = len(list(runs.glob("*.parquet")))
        out, err = proc.communicate(timeout=300)
    finally:
        _stop(proc)
    assert 4 <= n_killed < 24, "the worker was not killed mid-study"
    assert proc.returncode == 0, err
    runs = table(store)
    assert runs["key"].is_unique and len(runs) == 24
    pd.testing.assert_frame_equal(runs, reference, check_exact=True)


FAILING = """
name = "failing"
family = "chapter5"
kpis = ["rop"]
[run]
t_end = 2.0
t_start = 1.0
[grid.product]
"bha.prox_max_iter" = [1, 200]
"""


def test_study_with_a_failed_run_exits_non_zero(tmp_path):
    """A JOR budget of one iteration stops the run (prox not converged): exit status 1,
    also on the rerun, where the failed run is stored and not retried."""
    path = tmp_path / "failing.toml"
    path.write_text(FAILING)
    store = tmp_path / "store"
    cmd = CLI + [str(path), "--store", str(store), "--workers", "1", "--quiet"]
    for ran in (2, 0):
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        assert done.returncode == 1, (done.stdout, done.stderr)
        assert f"{ran} run now, 1 failed, 1 not valid" in done.stdout, done.stdout
    rows = Store(store).read_runs()
    assert sorted(rows["status"]) == ["failed", "ok"]


def test_shutdown_filter_drops_closed_connections_only():
    """Inside the shutdown context a CommClosedError record is dropped and any other error
    record is printed; outside it nothing is dropped."""
    from distributed.comm.core import CommClosedError

    stream = io.StringIO()
    handler = logging.StreamHandler(stream)
    logger = logging.getLogger("distributed.client")
    logger.addHandler(handler)          # beside Dask's own handler of this logger

    def log(exc):
        try:
            raise exc
        except Exception:
            logger.exception("while closing")
        text = stream.getvalue()
        stream.seek(0)
        stream.truncate()
        return text

    closed = CommClosedError("in <TCP (closed) Client->Scheduler>: Stream is closed")
    try:
        with _quiet_closed_comms():
            assert log(closed) == ""
            assert "ValueError: real" in log(ValueError("real"))
        assert "CommClosedError" in log(closed)
    finally:
        logger.removeHandler(handler)

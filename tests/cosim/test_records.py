"""Bounded records: chunks streamed to disk, unbounded stop times, interrupts and write
faults that stop the run with a clear cause and keep the rows written."""
import json
import os
import resource
import signal
import subprocess
import sys
import time

import numpy as np
import pyarrow.parquet as pq

from cosim_systems import oscillator, toml
from drillcosim.cosim.master import simulate
from drillcosim.cosim.records import read_results
from drillcosim.cosim.system import parse_system


def _with_fail(fmus, t_fail, **top):
    data = oscillator(fmus, **top)
    data["components"]["fail"] = {"fmu": str(fmus["toy_fail"]), "parameters": {"t_fail": t_fail}}
    return data


def test_a_huge_stop_time_allocates_nothing_up_front(toy_fmus):
    """stop_time = 1e12 s at h = 1 s: the record grows with the run (a component stops
    it at t = 2000 s), instead of 1e12 rows allocated before the first step."""
    run = simulate(parse_system(_with_fail(toy_fmus, 2000.0, stop_time=1e12, macro_step=1.0)))
    assert run.status == "failed" and "t = 2000.0 s" in run.message
    np.testing.assert_array_equal(run.time, np.arange(2001.0))


def test_records_stream_in_chunks_and_read_back(toy_fmus, tmp_path):
    ref = simulate(parse_system(oscillator(toy_fmus, stop_time=50.0)))
    run = simulate(parse_system(oscillator(toy_fmus, stop_time=50.0)), out_dir=tmp_path,
                   chunk_rows=64)
    assert run.ok and run.rows == 501 and run.values == {}
    assert pq.ParquetFile(tmp_path / "results.parquet").num_row_groups == 8   # ceil(501 / 64)
    back = read_results(tmp_path)
    assert back.status == "ok" and back.metadata["rows"] == 501
    for name, column in ref.values.items():
        np.testing.assert_array_equal(back.values[name], column)
    window = read_results(tmp_path, columns=["mass.x"], t_min=40.0)
    assert list(window.values) == ["mass.x"] and window.time[0] == 40.0
    np.testing.assert_array_equal(window.values["mass.x"], ref.values["mass.x"][400:])


_LONG_RUN = """
import dataclasses, re, sys
from drillcosim.cosim.master import simulate
from drillcosim.cosim.system import load_system
system = load_system(sys.argv[1])
# a short run first: numba's one-off compilation (with a cold cache ~1.7 GB) is not the run's
simulate(dataclasses.replace(system, stop_time=system.start_time + 10 * system.macro_step))
with open("/proc/self/clear_refs", "w") as f:   # reset the peak RSS (VmHWM), Linux >= 4.0
    f.write("5")
r = simulate(system, out_dir=sys.argv[2], chunk_rows=1024)
status = open("/proc/self/status").read()
print(r.status, r.rows, re.search(r"VmHWM:\\s+(\\d+) kB", status).group(1))
"""


def test_a_run_of_1e5_seconds_stays_under_500_MB(toy_fmus, tmp_path):
    system = tmp_path / "long.toml"
    system.write_text(toml(oscillator(toy_fmus, stop_time=1e5, macro_step=0.5)))
    out = subprocess.run([sys.executable, "-c", _LONG_RUN, str(system), str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    status, rows, peak_kb = out.stdout.split()
    print(f"peak RSS {int(peak_kb) / 1024:.0f} MB for {rows} rows")
    assert status == "ok" and int(rows) == 200001
    assert int(peak_kb) < 500 * 1024
    assert pq.ParquetFile(tmp_path / "out" / "results.parquet").metadata.num_rows == 200001


def _cli(args, **kw):
    return subprocess.Popen([sys.executable, "-m", "drillcosim.app.cli", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def _written(out) -> int:
    csv = out / "results.csv"
    return csv.read_text().count("\n") if csv.is_file() else 0


def test_interrupted_run_keeps_its_rows(toy_fmus, tmp_path):
    for sig in (signal.SIGINT, signal.SIGTERM):
        system = tmp_path / "forever.toml"
        system.write_text(toml(oscillator(toy_fmus, stop_time=1e12, macro_step=1.0)))
        out = tmp_path / sig.name
        proc = _cli(["run", str(system), "--out", str(out), "--quiet", "--no-plots"])
        deadline = time.monotonic() + 120
        while _written(out) < 2 * 8192 and time.monotonic() < deadline:   # two chunks
            time.sleep(0.2)
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=60)
        assert proc.returncode == 1, stderr
        assert stdout.startswith("interrupted: ") and sig.name in stdout
        meta = json.loads((out / "metadata.json").read_text())
        back = read_results(out)
        assert meta["status"] == back.status == "interrupted"
        assert meta["rows"] == len(back.time) >= 2 * 8192
        np.testing.assert_array_equal(back.time, np.arange(len(back.time)) * 1.0)


def test_unwritable_output_folder_is_a_user_error(toy_fmus, tmp_path):
    system = tmp_path / "s.toml"
    system.write_text(toml(oscillator(toy_fmus)))
    blocker = tmp_path / "file"
    blocker.write_text("")
    proc = _cli(["run", str(system), "--out", str(blocker / "out"), "--quiet"])
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 2 and stdout == ""
    assert stderr.startswith(f"error: cannot write results to {blocker / 'out'}")
    assert stderr.count("\n") == 1


def test_full_disk_stops_with_the_cause_and_keeps_the_rows_written(toy_fmus, tmp_path):
    """A file-size limit of 2 MB (RLIMIT_FSIZE) in the child: the CSV reaches it first."""
    system = tmp_path / "s.toml"
    system.write_text(toml(oscillator(toy_fmus, stop_time=1e12, macro_step=1.0)))
    out = tmp_path / "out"
    limit = 2 * 1024 * 1024

    def small_disk():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    proc = _cli(["run", str(system), "--out", str(out), "--quiet", "--no-plots"],
                preexec_fn=small_disk)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 1, stderr
    assert stdout.startswith("failed: ") and "File too large" in stdout
    meta = json.loads((out / "metadata.json").read_text())
    back = read_results(out)
    assert meta["status"] == "failed" and "File too large" in meta["message"]
    assert meta["rows"] == len(back.time) > 0
    np.testing.assert_array_equal(back.time, np.arange(len(back.time)) * 1.0)
    assert os.path.getsize(out / "results.csv") <= limit

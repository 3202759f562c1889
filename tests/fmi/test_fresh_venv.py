"""The FMUs in a Python that has never seen drillcosim: a new virtual environment holding
only fmpy, numpy, numba, scipy and libcosimpy (the versions of this one, so pip takes them
from its cache), no drillcosim, no pythonfmu and no source tree on the path.  In it, one
process runs the five component FMUs with fmpy at its default arguments, one after
another in both orders, the chapter-5 AST system from its SSP package with libcosim, and
DrillString.fmu; the results must be the project master's (Jacobi) bit for bit."""
import importlib.metadata
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from drillcosim.cosim.container import build_drillstring
from drillcosim.cosim.master import simulate
from drillcosim.cosim.ssp import export_ssp
from drillcosim.presets import chapter5
from drillcosim.systems.chapter5 import system_description, write_system_file

PACKAGES = ("fmpy", "numpy", "numba", "scipy", "libcosimpy")
T_END = 0.05   # s: 50 macro steps of 1 ms, the bit-rock and BHA responding to the pipe


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    """A virtual environment with only PACKAGES (pinned to this Python's versions)."""
    root = tmp_path_factory.mktemp("fresh_venv")
    subprocess.run([sys.executable, "-m", "venv", str(root / "env")], check=True, timeout=300)
    python = root / "env" / "bin" / "python"
    pins = [f"{p}=={importlib.metadata.version(p)}" for p in PACKAGES]
    done = subprocess.run([str(python), "-m", "pip", "install", "-q", *pins],
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, f"pip install {pins} failed:\n{done.stderr[-3000:]}"
    return python


PROBE = """
    import json, sys
    import numba, numpy
    for name in ("drillcosim", "pythonfmu"):
        assert __import__("importlib").util.find_spec(name) is None, name
    numba.njit(lambda x: x[0] + 1.0)(numpy.zeros(1))   # the README's step for a Python host
    from fmpy import read_model_description, simulate_fmu

    fmus, ssp, drillstring, steps = sys.argv[1:5]
    fmus, steps = json.loads(fmus), int(steps)
    out = {"rows": []}
    for path in fmus + fmus[::-1]:   # each FMU after every other kind, folders deleted
        stop = float(read_model_description(path).defaultExperiment.stopTime)
        out["rows"].append([float(simulate_fmu(path)["time"][-1]), stop])   # short: failed

    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    execution = CosimExecution.from_ssp_file(ssp, 1_000_000)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    bha = execution.slave_index_from_instance_name("bha")
    vr = [v.valueReference for v in read_model_description(fmus[2]).modelVariables
          if v.name == "V_b"]
    V_b = []
    for _ in range(steps):
        assert execution.step(1)
        V_b.append(observer.last_real_values(bha, vr)[0])
    out["libcosim_V_b"] = V_b

    result = simulate_fmu(drillstring, output=["V_b"])
    out["drillstring_V_b"] = result["V_b"].tolist()
    print("RESULT", json.dumps(out))
"""


def test_fmus_ssp_and_drillstring_run_in_a_fresh_venv(venv, project_fmus, tmp_path):
    paths = [project_fmus[n][0] for n in ("DrillPipe", "BitRock", "BhaAst", "LumpedPipe",
                                          "BhaLumped", "TopDrive", "Drawworks")]
    system = chapter5(model="AST")
    fmu_dir = tmp_path / "fmus"
    fmu_dir.mkdir()
    for p in paths[:3]:
        (fmu_dir / p.split("/")[-1]).write_bytes(open(p, "rb").read())
    toml = write_system_file(system_description(system, fmu_dir, T_END, algorithm="jacobi"),
                             tmp_path / "ast.toml")
    ssp = export_ssp(toml, tmp_path / "ast.ssp")
    drillstring = build_drillstring(toml, tmp_path / "container")
    steps = round(T_END / system.pipe.dt)
    done = subprocess.run([str(venv), "-I", "-c", textwrap.dedent(PROBE), json.dumps(paths),
                           str(ssp), str(drillstring), str(steps)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-4000:]
    out = json.loads(done.stdout.split("RESULT", 1)[1].splitlines()[0])
    assert all(abs(last - stop) < 1e-9 * stop for last, stop in out["rows"]), out["rows"]
    master = simulate(toml)
    V_b = np.asarray(master.values["bha.V_b"])
    assert out["libcosim_V_b"] == V_b[1:].tolist()                 # t_1 .. t_N
    assert out["drillstring_V_b"] == V_b.tolist()                  # t_0 .. t_N

"""Fault injection: ToyFault.fmu (toy_fault.c) answers fmi2Discard, fmi2Error or fmi2Fatal
at a chosen step; under the project's master the run stops naming component, time and
cause, keeps every row it had (also on disk), and makes no call FMI 2.0 forbids after
fmi2Error / fmi2Fatal (the toy aborts the host if it does: hence a subprocess)."""
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from toys import build_fault_fmu

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler (cc)")

_RUN = """
import json, sys
from drillcosim.cosim.master import simulate
from drillcosim.cosim.records import read_results, write_results
from drillcosim.cosim.system import parse_system
result = simulate(parse_system(json.loads(sys.argv[1])))
write_results(result, sys.argv[2])
back = read_results(sys.argv[2])
print(json.dumps(dict(status=back.status, message=back.message, time=back.time.tolist(),
                      **{k: v.tolist() for k, v in back.values.items()})))
"""

_AFTER_FATAL = """
import sys
sys.path.insert(0, sys.argv[3])
from fmi_harness import Instance
inst = Instance(sys.argv[1], sys.argv[2])
inst.call("setInteger", inst.vr("status"), [4])
inst.call("setReal", inst.vr("t_fault"), [0.0])
for call in (("setupExperiment", None, 0.0), ("enterInitializationMode",), ("exitInitializationMode",)):
    inst.call(*call)
print(inst.call("doStep", 0.0, 0.1)[0], flush=True)
inst.call("doStep", 0.1, 0.1)   # forbidden after fmi2Fatal
"""


@pytest.fixture(scope="module")
def fault_fmu(tmp_path_factory):
    return build_fault_fmu(tmp_path_factory.mktemp("fault"))


def _system(toy_fmus, fault_fmu, t_fault, status):
    return dict(stop_time=1.0, macro_step=0.1,
                components={"mass": {"fmu": str(toy_fmus["toy_mass"])},
                            "spring": {"fmu": str(toy_fmus["toy_spring"])},
                            "fault": {"fmu": str(fault_fmu),
                                      "parameters": {"t_fault": t_fault, "status": status}}},
                connections=[["mass.v", "spring.v"], ["spring.F", "mass.F"], ["mass.x", "fault.u"]])


@pytest.fixture(scope="module")
def clean(toy_fmus, fault_fmu, tmp_path_factory):
    """The same system with the fault never reached."""
    run = _run(_system(toy_fmus, fault_fmu, 99.0, 2), tmp_path_factory.mktemp("clean"))
    assert run["status"] == "ok" and len(run["time"]) == 11
    return run


def _run(data, out):
    proc = subprocess.run([sys.executable, "-c", _RUN, json.dumps(data), str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"host exited with {proc.returncode}: {proc.stderr[-3000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("status, name", [(2, "Discard"), (3, "Error"), (4, "Fatal")])
def test_master_stops_naming_component_time_cause_and_keeps_its_rows(toy_fmus, fault_fmu, clean,
                                                                      tmp_path, status, name):
    got = _run(_system(toy_fmus, fault_fmu, 0.5, status), tmp_path / "faulty")
    assert got["status"] == "failed"
    assert got["message"] == (f"component 'fault' failed in fmi2DoStep from t = 0.5 s (macro "
                              f"step 5, h = 0.1 s) with fmi2{name}: injected fmi2{name} at "
                              f"t = 0.5 s (t_fault = 0.5 s)")
    np.testing.assert_array_equal(got["time"], np.arange(6) * 0.1)   # t_0 .. t_5, read back
    for column in ("mass.x", "mass.v", "spring.F", "fault.u_last", "fault.y"):
        np.testing.assert_array_equal(got[column], clean[column][:6], err_msg=column)


def test_the_toy_aborts_a_master_that_calls_after_fatal(fault_fmu, tmp_path):
    """The check above can fail: a forbidden call after fmi2Fatal kills the host."""
    from pathlib import Path
    from fmpy import extract
    proc = subprocess.run([sys.executable, "-c", _AFTER_FATAL, str(fault_fmu),
                           extract(str(fault_fmu)), str(Path(__file__).parent)],
                          capture_output=True, text=True, timeout=120)
    assert proc.stdout.strip() == "4"   # the injected fmi2Fatal
    assert proc.returncode != 0 and "fmi2DoStep called after fmi2Fatal" in proc.stderr

"""The linux64 front of the FMUs (drillcosim.cosim.fmi_shim): its exports, its thread-local
status, its answer after fmi2Fatal, and the FMU without it.  FMUs run in subprocesses (a
crash of the host must fail the test, not kill pytest)."""
import ctypes
import json
import subprocess
import sys
import textwrap
import threading
import zipfile
from pathlib import Path

import fmpy
import pytest

from drillcosim.cosim import fmi_shim
from drillcosim.cosim.build import BuildError, build_fmu
from drillcosim.fmus.common.fmi import SHIM_STATUS_FUNCTION
from fmi_harness import has_front

HERE = Path(__file__).parent
pytestmark = pytest.mark.skipif(fmi_shim.compiler() is None, reason="needs a C compiler")

FMI2_CS = ("GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment "
           "EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger "
           "GetBoolean GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate "
           "FreeFMUstate SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate "
           "GetDirectionalDerivative SetRealInputDerivatives GetRealOutputDerivatives DoStep "
           "CancelStep GetStatus GetRealStatus GetIntegerStatus GetBooleanStatus "
           "GetStringStatus").split()


@pytest.fixture(scope="module")
def front(tmp_path_factory) -> Path:
    """The compiled front alone in a folder (no pythonfmu library beside it)."""
    path = tmp_path_factory.mktemp("front") / "Front.so"
    path.write_bytes(fmi_shim.compile_shim(fmi_shim.compiler()))
    return path


def test_front_compiles_without_warnings():
    proc = subprocess.run(
        [fmi_shim.compiler(), "-fsyntax-only", "-Wall", "-Wextra", "-Werror",
         f"-I{Path(fmpy.__file__).parent / 'c-code'}", f'-DINNER_NAME="{fmi_shim.INNER_NAME}"',
         f"-DSTATUS_FUNCTION={SHIM_STATUS_FUNCTION}", str(fmi_shim.SOURCE)],
        capture_output=True, text=True)
    assert proc.returncode == 0 and not proc.stderr, proc.stderr


def test_front_exports_the_fmi2_cosimulation_functions_and_the_status_function(front):
    lib = ctypes.CDLL(str(front))
    missing = [n for n in ["fmi2" + f for f in FMI2_CS] + [SHIM_STATUS_FUNCTION]
               if not hasattr(lib, n)]
    assert missing == []
    assert not hasattr(lib, "settle_rare") and not hasattr(lib, "load")   # nothing else


def test_pending_status_belongs_to_the_calling_thread(front):
    status = getattr(ctypes.CDLL(str(front)), SHIM_STATUS_FUNCTION)
    assert status(-1) == -1   # none pending
    assert status(3) == -1
    seen = []
    thread = threading.Thread(target=lambda: seen.extend([status(2), status(-1)]))
    thread.start()
    thread.join()
    assert seen == [-1, 2]   # the other thread saw none of ours, only its own
    assert status(-1) == 3    # ours is still pending


def test_instantiate_without_pythonfmu_library_fails_naming_it(front):
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    log = []
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, cat, msg:
                                              log.append((status, msg.decode())))
    lib = ctypes.CDLL(str(front))
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    c = lib.fmi2Instantiate(b"x", 1, b"guid", b"file:///nowhere", ctypes.byref(callbacks), 0, 0)
    assert c is None
    assert len(log) == 1 and log[0][0] == 4 and fmi_shim.INNER_NAME in log[0][1], log


def _run(script: str, *args) -> list:
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(script), str(HERE), *map(str, args)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"host exited with {proc.returncode}: {proc.stderr[-3000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


_PROLOGUE = """
import ctypes, gc, json, os, sys
sys.path.insert(0, sys.argv[1])
from fmpy import extract
from drillcosim.cosim.master import init_numba_in_host
from fmi_harness import Instance
init_numba_in_host()

def started(fmu, unzip, name, **values):
    inst = Instance(fmu, unzip, name)
    for key, value in values.items():
        inst.call("setString" if isinstance(value, str) else "setReal", inst.vr(key), [value])
    for call in (("setupExperiment", None, 0.0), ("enterInitializationMode",),
                 ("exitInitializationMode",)):
        assert inst.call(*call)[0] == 0, (call, inst.log)
    return inst
"""

_PENDING = _PROLOGUE + """
fmu, unzip = sys.argv[2], extract(sys.argv[2])
ident = os.path.basename(fmu)[:-4]
inst = started(fmu, unzip, "p", t_fail=0.1)
lib = ctypes.PyDLL(os.path.join(unzip, "binaries", "linux64", ident + ".so"),
                   mode=os.RTLD_NOLOAD | os.RTLD_NOW)   # the front the host has loaded
status = getattr(lib, sys.argv[3])
raw = lambda name, *args: getattr(inst.fmu.dll, name)(inst.fmu.component, *args)
get = lambda: raw("fmi2GetReal", (ctypes.c_uint * 1)(inst.vr("y")[0]), 1, (ctypes.c_double * 1)())
out = []
status(3); out.append(get())                          # pending fmi2Error answers a legal call
out.append(get())                                     # and is cleared by it
status(1); out.append(raw("fmi2DoStep", 0.0, 0.1, 1))
status(1); out.append(raw("fmi2DoStep", 0.1, 0.1, 1))  # pythonfmu's fmi2Discard is worse
inst.call("freeInstance")
print(json.dumps(out))
"""


def test_front_answers_the_worse_of_pythonfmu_and_the_pending_status(toy_fmus):
    assert _run(_PENDING, toy_fmus["toy_fail"], SHIM_STATUS_FUNCTION) == [3, 0, 1, 2]


_BROKEN = '''
import numpy as np
from drillcosim.fmus.common.fmi import SteppedSlave, Var
from drillcosim.fmus.common.state import StateFields


class Broken(BaseException):
    """Not an Exception: escapes the slave's own fmi2Fatal path."""


class BrokenStepper:
    inputs, outputs = (), ("y",)

    def __init__(self):
        self.y = np.zeros(1)
        self.state_fields = StateFields()

    def step(self, t, dt, u):
        raise Broken("beyond repair")


class ToyBroken(SteppedSlave):
    variables = (Var.output("y", 0.0, "", "always zero"),)

    def make_stepper(self, params):
        return BrokenStepper()
'''

_AFTER_FATAL = _PROLOGUE + """
out = []
for fmu, values in json.loads(sys.argv[2]):
    unzip = extract(fmu)
    for k in range(3):
        inst = started(fmu, unzip, f"f{k}", **values)
        y = inst.vr("y")
        step, get = inst.call("doStep", 0.0, 0.1), inst.call("getReal", y)
        out.append([step[0], get[0], [m for _, m in get[2]], inst.call("freeInstance")[0]])
    inst = started(fmu, unzip, "after")
    out.append([inst.call("doStep", 0.0, 0.1)[0], inst.call("freeInstance")[0]])
gc.collect()
out.append(sum(type(o).__name__ in ("ToyFail", "ToyBroken") for o in gc.get_objects()))
print(json.dumps(out))
"""


def test_after_fmi2_fatal_nothing_reaches_pythonfmu_and_free_is_safe(toy_fmus, tmp_path):
    """A stepper's exception (the slave's fmi2Fatal path) and a BaseException escaping the
    slave: fmi2Fatal, then every call fmi2Fatal with a log and no crash, fmi2FreeInstance
    safe three times over, a new instance steps, and no slave instance is left behind."""
    script = tmp_path / "toy_broken.py"
    script.write_text(_BROKEN)
    broken = build_fmu(script, tmp_path)
    cases = [[str(toy_fmus["toy_fail"]), {"mode": "error", "t_fail": 0.0}], [str(broken), {}]]
    *runs, alive = _run(_AFTER_FATAL, json.dumps(cases))
    refusal = "fmi2GetReal refused: the instance answered fmi2Fatal; only fmi2FreeInstance may follow"
    for case in range(2):
        for k in range(3):
            assert runs[4 * case + k] == [4, 4, [f"f{k}: {refusal}"], 0], runs
    assert runs[3] == [0, 0]       # ToyFail with its default t_fail = 1 s steps
    assert runs[7] == [4, 0]       # ToyBroken never steps, and is freed all the same
    assert alive == 0


_FIRST_REFUSALS = _PROLOGUE + """
fmu, unzip = sys.argv[2], extract(sys.argv[2])
inst = Instance(fmu, unzip, "a")
r = inst.call("doStep", 0.0, 0.1)
out = [[r[0], [s for s, _ in r[2]]], inst.call("freeInstance")[0]]
inst = started(fmu, unzip, "b")
r = inst.call("setReal", inst.vr("m"), [5.0])
out += [[r[0], [s for s, _ in r[2]]], inst.call("freeInstance")[0]]
print(json.dumps(out))
"""


@pytest.mark.parametrize("with_front", [True, False])
def test_fmu_without_front_answers_as_pythonfmu_allows(tmp_path, monkeypatch, with_front):
    """Without a C compiler the FMU keeps pythonfmu's binary: a refused call is logged
    with status fmi2Error but answered fmi2OK (doStep: fmi2Discard)."""
    if not with_front:
        monkeypatch.setattr(fmi_shim, "compiler", lambda: None)
    fmu = build_fmu(HERE / "toy_mass.py", tmp_path)
    assert has_front(str(fmu)) is with_front
    names = zipfile.ZipFile(fmu).namelist()
    assert "binaries/linux64/ToyMass.so" in names and "binaries/win64/ToyMass.dll" in names
    step, free_a, set_fixed, free_b = _run(_FIRST_REFUSALS, fmu)
    assert step == [3 if with_front else 2, [3]]
    assert set_fixed == [3 if with_front else 0, [3]]
    assert free_a == free_b == 0


def test_cc_naming_no_compiler_is_a_build_error(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    with pytest.raises(BuildError, match="CC = 'no-such-compiler-xyz' is not an executable"):
        build_fmu(HERE / "toy_mass.py", tmp_path)


_LOGGING_OFF = _PROLOGUE + """
fmu, unzip = sys.argv[2], extract(sys.argv[2])
out = []
for k, (at_start, later) in enumerate([(False, None), (False, True), (True, False)]):
    inst = Instance(fmu, unzip, f"q{k}", logging_on=at_start)
    if later is not None:
        inst.call("setDebugLogging", later, [])
    for call in (("setupExperiment", None, 0.0), ("enterInitializationMode",),
                 ("exitInitializationMode",)):
        inst.call(*call)
    status, _, log = inst.call("doStep", 5.0, 0.1)   # off the FMU's time: refused
    out.append([status, [s for s, _ in log]])
    inst.call("freeInstance")
print(json.dumps(out))
"""


def test_errors_reach_the_host_with_logging_off(toy_fmus):
    """pythonfmu logs nothing while debug logging is off; the front keeps it on and passes
    warnings and worse to the host whatever its loggingOn (FMI 2.0 fmi2Instantiate)."""
    runs = _run(_LOGGING_OFF, toy_fmus["toy_mass"])
    assert runs == [[3, [3]], [3, [3]], [3, [3]]], runs


_EXCHANGE = _PROLOGUE + """
fmu, unzip = sys.argv[2], extract(sys.argv[2])

def slave(name):   # the instance's Python slave, its get / set methods counted
    found = [o for o in gc.get_objects() if type(o).__name__ == "TopDrive"
             and o.instance_name == name]
    assert len(found) == 1, found
    s = found[0]
    for method in ("get_real", "get_integer", "set_real"):
        def counted(*args, _f=getattr(s, method), _m=method):
            calls[_m] = calls.get(_m, 0) + 1
            return _f(*args)
        setattr(s, method, counted)
    return s

calls = {}
inst = started(fmu, unzip, "td")
s = slave("td")
outs, ins = inst.vr("Omega_0", "T_m"), inst.vr("T_0", "Omega_set")
out = {"bound": s._exchange is not None}
inst.call("setReal", ins, [1.0e6, 5.5])
out["u"] = s._u.tolist()
inst.call("doStep", 0.0, 0.01)
out["y"] = [inst.call("getReal", outs)[1], inst.call("getInteger", inst.vr("saturated"))[1],
            s._y.tolist()]
out["front"] = dict(calls)                               # none of these reached Python
inst.call("setReal", inst.vr("T_0"), [float("nan")])     # not finite: the slave's business
out["nan"] = [s._inputs_unchecked, inst.call("doStep", 0.01, 0.01)[0]]
mixed = inst.call("getReal", outs + inst.vr("J_td"))
out["mixed"] = [mixed[0], mixed[1][:2] == s._y[:2].tolist()]
out["forwarded"] = dict(calls)
del s   # the counted methods hold the old slave in a cycle
inst.call("reset")
gc.collect()
for call in (("setupExperiment", None, 0.0), ("enterInitializationMode",),
             ("exitInitializationMode",)):
    inst.call(*call)
s = slave("td")
out["reset"] = [s._exchange is not None, inst.call("getReal", outs)[1] == s._y[:2].tolist()]
inst.call("freeInstance")
print(json.dumps(out))
"""


def test_front_answers_the_exchange_of_a_macro_step_from_the_slaves_table(project_fmus):
    """fmi2GetReal / fmi2GetInteger of outputs and fmi2SetReal of inputs go to the slave's
    arrays through its exchange table without a Python call, and give what the slave
    holds; a non-finite input, a parameter among the outputs and the instance after
    fmi2Reset take the slave's own path (its check, its get, its new table)."""
    out = _run(_EXCHANGE, project_fmus["TopDrive"][0])
    assert out["bound"] is True
    assert out["u"] == [1.0e6, 5.5]
    real, integer, y = out["y"]
    assert real == y[:2] and integer == [int(y[2])] and y[2] == 1.0   # T_0 > T_max: saturated
    assert out["front"] == {}
    assert out["nan"] == [True, 2]                                  # fmi2Discard
    assert out["mixed"] == [0, True]
    assert out["forwarded"] == {"set_real": 1, "get_real": 1}
    assert out["reset"] == [True, True]

"""The FMI status checks of one FMU, run as a script in a subprocess (so that a crash of
the host fails the test instead of killing pytest):

    python fmi_checks.py FMU UNZIP_DIR   ->  one JSON line {check: null or failure text}

Checks (FMI 2.0 sec. 4.2.4): a refused call is fmi2Error with an fmi2Error log message,
or, for an FMU without drillcosim's linux64 front (``FRONT`` False, see
drillcosim.cosim.fmi_shim), fmi2OK / fmi2Discard (doStep) with that log message.
``state``: wrong-state and wrong-variable calls refused, the instance freeable;
``inputs``: a NaN / inf Real input is fmi2Discard with a log naming it and the state
unchanged (a retry continues exactly as a clean run); ``time``: a step off the FMU's time
or after fmi2Terminate refused; ``saved_state``: a state saved in each state but
fmi2Fatal's restores (also serialized), unreadable bytes are refused, a saved state takes
the instance out of the error state.
"""
from __future__ import annotations

import json
import math
import sys
import traceback

from fmi_harness import DISCARD, ERROR, OK, Instance, has_front

# Input values that keep every component moving (the FMUs' start values are mostly 0).
INPUTS = {"V_b": 1e-3, "Omega_b": 10.0, "V_L": 1e-3, "Omega_L": 10.0, "Omega_0": 10.0,
          "H_0": 1e4, "W_L": 1e4, "T_L": 100.0, "W_c": 1e4, "T_c": 100.0, "W_f_max": 1e4,
          "f_ratio": 0.01, "W_f": 100.0, "T_f": 1.0}


FRONT = True
"""Whether the FMU under test has the front (set from the FMU in :func:`main`)."""


def refused(result, step: bool = False) -> bool:
    status, _, log = result
    answer = ERROR if FRONT else DISCARD if step else OK
    return status == answer and any(s == ERROR for s, _ in log)


class Check(AssertionError):
    pass


def expect(condition: bool, what: str, result=None):
    if not condition:
        raise Check(f"{what}: got {result!r}")


def started(fmu, unzip, name="probe"):
    """An instance after exitInitializationMode, inputs at INPUTS; and its step dt."""
    inst = Instance(fmu, unzip, name)
    dt = float(inst.vars["dt"].start) if "dt" in inst.vars else 1e-3
    for call in (("setupExperiment", None, 0.0), ("enterInitializationMode",),
                 ("exitInitializationMode",)):
        r = inst.call(*call)
        expect(r[0] == OK and not r[2], f"{call[0]} on the defaults", r)
    names = inst.names("input")
    inst.call("setReal", inst.vr(*names), [INPUTS.get(n, 1.0) for n in names])
    return inst, dt


def outputs(inst):
    return inst.call("getReal", inst.vr(*inst.names("output")))[1]


def check_state(fmu, unzip):
    inst = Instance(fmu, unzip)
    r = inst.call("doStep", 0.0, 1e-3)
    expect(refused(r, step=True), "doStep before initialization is refused with a log", r)
    expect(inst.call("freeInstance")[0] == OK, "freeInstance after a refused doStep")

    inst, dt = started(fmu, unzip)
    fixed = next(v.name for v in inst.md.modelVariables
                 if v.causality == "parameter" and v.type == "Real")
    r = inst.call("setReal", inst.vr(fixed), [1.0])
    expect(refused(r), f"setReal of the fixed parameter {fixed} after initialization", r)
    r = inst.call("doStep", 0.0, dt)
    expect(refused(r, step=True), "doStep in the error state is refused", r)
    expect(inst.call("reset")[0] == OK, "reset after a refused call")
    inst.call("setupExperiment", None, 0.0)
    r = inst.call("getReal", inst.vr(inst.names("output")[0]))
    expect(refused(r), "getReal in state instantiated", r)
    expect(inst.call("freeInstance")[0] == OK, "freeInstance after reset")

    inst, dt = started(fmu, unzip)
    out = inst.vr(inst.names("output")[0])
    for call in (("setReal", out, [1.0]), ("getInteger", out), ("getReal", [10 ** 6]),
                 ("enterInitializationMode",), ("setupExperiment", None, 0.0)):
        r = inst.call(*call)
        expect(refused(r), f"{call[0]}{call[1:]} after initialization", r)
    expect(inst.call("freeInstance")[0] == OK, "freeInstance in the error state")


def check_inputs(fmu, unzip):
    clean, dt = started(fmu, unzip, "clean")
    probe, _ = started(fmu, unzip, "probe")
    names = probe.names("input")
    t = 0.0
    for k, name in enumerate(names * 2):
        bad = (math.nan, math.inf, -math.inf)[k % 3]
        before = outputs(probe)
        probe.call("setReal", probe.vr(name), [bad])
        r = probe.call("doStep", t, dt)
        expect(r[0] == DISCARD and any(name in m for _, m in r[2]),
               f"doStep with {name} = {bad} is fmi2Discard with a log naming {name}", r)
        expect(outputs(probe) == before, f"outputs unchanged after the discard of {name} = {bad}")
        probe.call("setReal", probe.vr(name), [INPUTS.get(name, 1.0)])
        for inst in (probe, clean):
            r = inst.call("doStep", t, dt)
            expect(r[0] == OK, f"{inst.fmu.instanceName}: doStep from t = {t}", r)
        t += dt
        expect(outputs(probe) == outputs(clean),
               f"after the discard of {name} = {bad} the run continues exactly as a clean run")
    for inst in (probe, clean):
        inst.call("terminate")
        inst.call("freeInstance")


def check_time(fmu, unzip):
    inst, dt = started(fmu, unzip)
    for k in range(3):
        expect(inst.call("doStep", k * dt, dt)[0] == OK, f"doStep from t = k dt, k = {k}")
    for t, what in ((5 * dt, "ahead"), (dt, "back"), (3 * dt + 0.05 * dt, "by 5% of a step")):
        r = inst.call("doStep", t, dt)
        expect(refused(r, step=True) and any("FMU's time" in m for _, m in r[2]),
               f"doStep from t = {t} (jump {what}) is refused naming the FMU's time", r)
        inst.call("reset")
        inst.call("setupExperiment", None, 0.0)
        inst.call("enterInitializationMode")
        inst.call("exitInitializationMode")
        for k in range(3):
            inst.call("doStep", k * dt, dt)
    expect(inst.call("terminate")[0] == OK, "terminate")
    r = inst.call("doStep", 3 * dt, dt)
    expect(refused(r, step=True), "doStep after terminate is refused", r)
    inst.call("freeInstance")


def round_trip(inst, where: str):
    """A state saved in the instance's current state restores as is, also through bytes
    (the outputs unchanged where they can be read); returns it, serialized."""
    r = inst.get_fmu_state()
    expect(r[0] == OK and not r[2], f"getFMUstate in state {where}", r)
    s = inst.call("serializeFMUstate", r[1])
    expect(s[0] == OK and s[1], f"serializeFMUstate in state {where}", s)
    d = inst.call("deSerializeFMUstate", s[1])
    expect(d[0] == OK, f"deSerializeFMUstate in state {where}", d)
    gettable = where not in ("instantiated",)
    before = outputs(inst) if gettable else None
    for state in (r[1], d[1]):
        t = inst.call("setFMUstate", state)
        expect(t[0] == OK and not t[2], f"setFMUstate in state {where}", t)
        expect(not gettable or outputs(inst) == before, f"outputs unchanged by the restore in {where}")
        inst.call("freeFMUstate", state)
    return s[1]


def check_saved_state(fmu, unzip):
    co = Instance(fmu, unzip).md.coSimulation
    expect(co.canGetAndSetFMUstate and co.canSerializeFMUstate,
           "canGetAndSetFMUstate and canSerializeFMUstate are true")
    inst = Instance(fmu, unzip)
    round_trip(inst, "instantiated")
    inst.call("setupExperiment", None, 0.0)
    inst.call("enterInitializationMode")
    round_trip(inst, "initialization mode")
    inst.call("exitInitializationMode")
    names = inst.names("input")
    inst.call("setReal", inst.vr(*names), [INPUTS.get(n, 1.0) for n in names])
    dt = float(inst.vars["dt"].start) if "dt" in inst.vars else 1e-3
    expect(inst.call("doStep", 0.0, dt)[0] == OK, "doStep")
    saved = round_trip(inst, "step complete")
    after_one = outputs(inst)
    expect(inst.call("doStep", dt, dt)[0] == OK, "doStep")
    expect(refused(inst.call("getReal", [10 ** 6])), "getReal of an unknown reference")
    round_trip(inst, "error")
    r = inst.call("setFMUstate", inst.call("deSerializeFMUstate", b"garbage")[1])
    expect(refused(r) and any("cannot be read" in m for _, m in r[2]),
           "setFMUstate of unreadable bytes is refused naming them", r)
    r = inst.call("setFMUstate", inst.call("deSerializeFMUstate", saved)[1])
    expect(r[0] == OK and outputs(inst) == after_one,
           "a state saved in step complete takes the instance out of the error state", r)
    expect(inst.call("doStep", dt, dt)[0] == OK, "doStep from the restored time")
    inst.call("terminate")
    round_trip(inst, "terminated")
    expect(inst.call("freeInstance")[0] == OK, "freeInstance after the state calls")


CHECKS = {"state": check_state, "inputs": check_inputs, "time": check_time,
          "saved_state": check_saved_state}

def main(fmu: str, unzip: str) -> dict:
    global FRONT
    FRONT = has_front(fmu)
    results = {}
    for name, check in CHECKS.items():
        try:
            check(fmu, unzip)
            results[name] = None
        except Check as exc:
            results[name] = str(exc)
        except Exception:
            results[name] = traceback.format_exc()
    return results


if __name__ == "__main__":
    from drillcosim.cosim.master import init_numba_in_host
    init_numba_in_host()
    print(json.dumps(main(*sys.argv[1:3])))

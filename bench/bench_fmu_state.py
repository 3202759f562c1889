"""Cost of the saved-state calls of the five FMUs through fmpy, as an external master pays it.

For each FMU (BitRock with both depth-of-cut models, BhaAst and BhaLumped with both BHA
models) with the parameters of its chapter's system (chapter 5 nominal, chapter 4 AST):
the number of values a saved state holds, fmi2GetFMUstate + fmi2SetFMUstate per pair of
calls (goal: under 20 us for the pipe's ~1000 doubles; the state freed each time), each
of the two alone (fmi2GetFMUstate with its fmi2FreeFMUstate), the
serialized size and fmi2SerializedFMUstateSize + fmi2SerializeFMUstate +
fmi2DeSerializeFMUstate per round.  For scale, fmpy's getReal of one output (the cost of a
call that does nothing).  The delay BitRock is first driven one second along a steady
descent, so that its history holds a delay's worth of live samples; the other components'
cost does not depend on their values and is timed right after exitInitializationMode.
Each figure is the best of several batches (the machine may be shared).

    python3 bench/bench_fmu_state.py   (about 20 s; FMUs are built into a temp folder)
"""
from __future__ import annotations

import math
import tempfile
import time
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from drillcosim.cosim.build import build_all
from drillcosim.cosim.master import init_numba_in_host
from drillcosim.fmus.common.state import SavedState
from drillcosim.presets import chapter4, chapter5
from drillcosim.systems import chapter5 as ch5_system
from drillcosim.systems import lumped as lumped_system

BATCHES = 7
CALLS = 2000
DRIVE = 1.0   # chosen: one second of descent, several delays (t_n ~ 0.1 s) [s]


def best_us(run, n: int = CALLS) -> float:
    """Best time per call over BATCHES batches of n calls of run() [us]."""
    run()
    best = math.inf
    for _ in range(BATCHES):
        t = time.perf_counter()
        for _ in range(n):
            run()
        best = min(best, (time.perf_counter() - t) / n)
    return best * 1e6


def instance(fmu: str, params: dict, name: str):
    """An fmpy instance after exitInitializationMode with ``params``; its variables."""
    md = read_model_description(fmu)
    inst = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    inst.instantiate()
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    variables = {v.name: v for v in md.modelVariables}
    for key, value in params.items():
        setter = {"Real": inst.setReal, "Integer": inst.setInteger,
                  "String": inst.setString}[variables[key].type]
        setter([variables[key].valueReference], [value])
    inst.exitInitializationMode()
    return inst, variables


def drive_delay(inst, variables, params: dict) -> None:
    """DRIVE seconds of steady drilling, U_b = U_ss + V_ss t, Phi_b = Omega_ss t."""
    vr = [variables[n].valueReference for n in ("V_b", "Omega_b", "U_b", "Phi_b")]
    dt, V, Omega, U = params["dt"], params["V_ss"], params["Omega_ss"], params["U_ss"]
    for k in range(round(DRIVE / dt)):
        t = k * dt
        inst.setReal(vr, [V, Omega, U + V * t, Omega * t])
        inst.doStep(t, dt)


def values_held(state: bytes) -> int:
    """Numbers in a serialized state (array elements and scalars, parameters included)."""
    saved = SavedState.from_bytes(state)

    def count(v):
        if isinstance(v, dict):
            return sum(count(x) for x in v.values())
        return getattr(v, "size", 1)
    return count(saved.fmi) + count(saved.component or {})


def measure(label: str, fmu: str, params: dict) -> None:
    inst, variables = instance(fmu, params, label)
    if params.get("doc_model") == "delay":
        drive_delay(inst, variables, params)
    state = inst.getFMUstate()
    first = [v.valueReference for v in variables.values() if v.causality == "output"][:1]

    def get_set():
        s = inst.getFMUstate()
        inst.setFMUstate(s)
        inst.freeFMUstate(s)

    def round_trip():
        s = inst.deSerializeFMUstate(inst.serializeFMUstate(state))
        inst.freeFMUstate(s)

    def get_free():
        inst.freeFMUstate(inst.getFMUstate())

    data = inst.serializeFMUstate(state)
    print(f"{label:22s} {values_held(data):7d} {best_us(get_set):9.1f} "
          f"{best_us(get_free):8.1f} {best_us(lambda: inst.setFMUstate(state)):8.1f} "
          f"{len(data):9d} {best_us(round_trip, CALLS // 10):10.1f} "
          f"{best_us(lambda: inst.getReal(first)):7.1f}")
    inst.freeFMUstate(state)
    inst.terminate()
    inst.freeInstance()


def main():
    init_numba_in_host()
    with tempfile.TemporaryDirectory(prefix="drillcosim_bench_state_") as tmp:
        build_all(tmp)
        ch5 = {m: ch5_system.system_description(chapter5(model=m), tmp, 1.0)["components"]
               for m in ("AST", "BM")}
        ch4 = {m: lumped_system.system_description(chapter4(m), tmp, 1.0)["components"]
               for m in ("AST", "BM")}
        cases = [("DrillPipe", ch5["AST"]["pipe"]), ("BitRock (transport)", ch5["AST"]["bitrock"]),
                 ("BhaAst (AST)", ch5["AST"]["bha"]), ("BhaAst (BM)", ch5["BM"]["bha"]),
                 ("LumpedPipe", ch4["AST"]["pipe"]), ("BitRock (delay)", ch4["AST"]["bitrock"]),
                 ("BhaLumped (AST)", ch4["AST"]["bha"]), ("BhaLumped (BM)", ch4["BM"]["bha"])]
        print(f"{'FMU':22s} {'values':>7s} {'get+set':>9s} {'get+free':>8s} {'set':>8s} "
              f"{'bytes':>9s} {'ser+deser':>10s} {'getReal':>7s}   [us per call]")
        for label, comp in cases:
            measure(label, comp["fmu"], comp["parameters"])


if __name__ == "__main__":
    main()

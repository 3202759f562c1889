"""Where the microseconds of one co-simulation macro step go, per component and call.

The chapter-5 AST string with a stiff TopDrive ahead of the pipe (four FMUs) at macro step
1 ms is set up and initialized by the project's master (drillcosim.cosim.master), then
each component's calls of one Gauss-Seidel macro step are timed one kind at a time:

- the master's own call (``set`` / ``do_step`` / ``get``: its loop over port groups, the
  value copies and the timers around the C call);
- the bare C call the master makes (fmi2SetReal / fmi2DoStep / fmi2GetReal / ...,
  through ctypes: the FMU's front, and for a call the front forwards, pythonfmu and the
  slave);
- the slave's Python method the call ends in (``set_real`` / ``do_step`` / ``get_real``
  / ``get_integer``, called directly: pythonfmu runs the slave in the host's interpreter),
  and its stepper's ``step``.

The C call minus the slave's method is what the front, ctypes and (forwarded) pythonfmu
add; the exchange answered by the front from the slave's table reaches no Python method.
doStep is timed on the running FMU (its time advances, its inputs held), so the numbers
are of a run that drifts from the nominal one, which does not change a step's cost.
Each figure is the best of several batches (the machine may be shared).

    python3 bench/bench_fmi_calls.py   (about 20 s; FMUs are built into a temp folder)
"""
from __future__ import annotations

import ctypes
import gc
import tempfile
from pathlib import Path

from bench_fmu_state import best_us
from drillcosim.cosim import master
from drillcosim.cosim.build import build_all
from drillcosim.cosim.system import parse_system
from drillcosim.presets import chapter5
from drillcosim.systems.chapter5 import system_description

H = 1e-3
STEPS = 200   # chosen: calls per batch of the stepping calls (0.2 s of the run each)


def slaves() -> dict:
    """The host's project slaves by instance name (those whose FMUs the master loaded)."""
    found = {}
    for obj in gc.get_objects():
        if type(obj).__name__ in ("TopDrive", "DrillPipe", "BitRock", "BhaAst"):
            found[obj.instance_name] = obj
    return found


def component_costs(inst, slave) -> dict:
    """Best us per call of each kind of ``inst`` (a master instance) and its ``slave``;
    the steps go on from the FMU's own time."""
    t_c, h_c = ctypes.c_double(), ctypes.c_double(H)
    clock = [slave._t]

    def master_step():
        t_c.value = clock[0]
        inst.do_step(t_c, h_c)
        clock[0] += H

    def slave_step():
        slave.do_step(clock[0], H)
        clock[0] += H

    out = {"master set": best_us(inst.set), "master get": best_us(inst.get),
           "master doStep": best_us(master_step, STEPS)}
    for g in inst.sets + inst.gets:
        out[f"C {g.name}({g.n.value})"] = best_us(lambda: g.call(inst._c, g.vrs, g.n, g.values))
    raw = master._hot_function(inst._lib, "fmi2DoStep")

    def c_step():
        t_c.value = clock[0]
        raw(inst._c, t_c, h_c, master._FMI2_TRUE)
        clock[0] += H

    out["C fmi2DoStep"] = best_us(c_step, STEPS)
    for g in inst.sets:
        vrs, values = list(g.vrs), g.items.tolist()
        out["py set_real"] = best_us(lambda: slave.set_real(vrs, values))
    for g in inst.gets:
        method = {"fmi2GetReal": slave.get_real, "fmi2GetInteger": slave.get_integer}[g.name]
        vrs = list(g.vrs)
        out[f"py {method.__name__}"] = best_us(lambda: method(vrs))
    out["py do_step"] = best_us(slave_step, STEPS)
    stepper, u = slave._stepper, slave._u
    out["py stepper.step"] = best_us(lambda: stepper.step(0.0, H, u), STEPS)
    return out


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(tmp)
        build_all(fmus)
        data = system_description(chapter5(model="AST"), fmus, 1000.0, macro_step=H,
                                  topdrive={})
        master.init_numba_in_host()
        run = master._Run(parse_system(data))
        try:
            run.load()
            run.wire()
            run.initialize()
            found = slaves()
            print("us per call, best of batches (AST + stiff TopDrive, macro step 1 ms)")
            for inst in run.ordered:
                costs = component_costs(inst, found[inst.name])
                print(f"{inst.name}: " + ", ".join(f"{k} {v:.2f}" for k, v in costs.items()))
        finally:
            run.close()


if __name__ == "__main__":
    main()

"""Property-based fuzzing of FMI call sequences against project FMUs, as a script run in
a subprocess (a crash of the host fails the calling test):

    python fmi_fuzz.py SEED EXAMPLES TRACE FMU UNZIP_DIR [FMU UNZIP_DIR ...]

Random legal and illegal orders of setupExperiment, enter/exitInitializationMode, set
and get (right and wrong variables, NaN / inf / finite inputs, parameters), doStep (on
and off the FMU's time, odd steps), terminate, reset, saving a state (in memory or through
bytes) and restoring one saved earlier in the sequence, ending with freeInstance.  A
restore brings back the state, time, inputs and parameters of the save (the outputs too,
where they can be read), or is refused: a state saved after exitInitializationMode into
an instance not past it, or one with other parameters.  Each call's status is checked against a model of FMI 2.0's state
machine (sec. 4.2.4; refused = fmi_checks.refused: fmi2Error, or without the linux64
front fmi2OK / fmi2Discard, with an fmi2Error log); after fmi2Fatal only freeInstance.
Before each sequence runs it is written to TRACE, so a crash names its sequence.
Finite inputs stay within |x| <= 1e3 (the bit-rock's transport sub-steps grow with the
speeds, without a bound yet).
"""
from __future__ import annotations

import math
import sys

import fmi_checks
from hypothesis import HealthCheck, given, seed, settings, strategies as st

from fmi_checks import INPUTS, refused
from fmi_harness import DISCARD, ERROR, OK, Instance, has_front

GETTABLE = ("init", "step", "failed", "terminated", "error")
SPECIAL = (math.nan, math.inf, -math.inf)


def ops(n_inputs: int, n_params: int):
    """A call sequence: an optional legal start, then random calls."""
    value = st.one_of(st.sampled_from(SPECIAL), st.floats(-1e3, 1e3), st.just(None))  # None: nominal
    steps = st.tuples(st.just("steps"), st.integers(1, 4))   # n steps of dt on time
    set_input = st.tuples(st.just("set_input"), st.integers(0, n_inputs - 1), value)
    call = st.one_of(   # one_of draws its branches alike: the legal ones come more than once
        steps, steps, steps, steps, steps, steps, set_input, set_input, set_input,
        st.tuples(st.just("setup"), st.sampled_from((0.0, 0.25))),
        st.tuples(st.sampled_from(("enter", "exit", "terminate", "reset", "get", "get_wrong"))),
        st.tuples(st.just("save"), st.booleans()),   # True: through bytes
        st.tuples(st.just("restore"), st.integers(0, 7)),
        st.tuples(st.just("set_param"), st.integers(0, n_params - 1),
                  st.sampled_from((1.0, 0.5, 2.0, -1.0, math.nan))),
        st.tuples(st.just("set_wrong"), st.sampled_from(("output", "unknown", "type"))),
        st.tuples(st.just("step"), st.sampled_from((1.0, 2.0, 0.7, 0.0, -1.0, math.nan)),
                  st.sampled_from((0, 0, 0, 1, -1))),
    )
    start = [("setup", 0.0), ("enter",), ("exit",)]
    return st.tuples(st.sampled_from((True, True, True, False)), st.lists(call, max_size=20)).map(
        lambda d: (start if d[0] else []) + d[1])


class Model:
    """The expected FMI 2.0 state of one instance, checking each call's answer."""

    def __init__(self, inst: Instance, counts: dict):
        self.inst, self.state, self.t, self.counts = inst, "instantiated", 0.0, counts
        self.inputs = inst.names("input")
        self.param_names = inst.names("parameter")
        self.outputs = inst.names("output")
        self.dt = float(inst.vars["dt"].start) if "dt" in inst.vars else 1e-3
        self.values = {n: float(inst.vars[n].start) for n in self.inputs}
        self.params = self.start_params()   # the values set
        self.built = False   # past a successful exitInitializationMode (has a component)
        self.saved = []      # (state pointer, what the model knew when it was saved)

    def start_params(self) -> dict:
        return {n: float(self.inst.vars[n].start) if self.inst.vars[n].type == "Real"
                else self.inst.vars[n].start for n in self.param_names}

    def expect(self, ok: bool, what: str, result):
        assert ok, f"{self.inst.md.modelName} in state {self.state!r}: {what}: got {result!r}"

    def legal(self, result, what):
        self.expect(result[0] == OK and not any(s >= ERROR for s, _ in result[2]),
                    f"{what} is answered fmi2OK without an error log", result)

    def refuse(self, result, what, step=False):
        self.expect(refused(result, step), f"{what} is refused with an fmi2Error log", result)
        self.state = "error"

    def run(self, call):
        inst, kind = self.inst, call[0]
        if self.state == "fatal":
            return   # FMI 2.0: nothing but freeInstance after fmi2Fatal
        if kind == "setup":
            r = inst.call("setupExperiment", None, call[1])
            if self.state == "instantiated":
                self.legal(r, "setupExperiment")
                self.t = call[1]
            else:
                self.refuse(r, "setupExperiment")
        elif kind in ("enter", "exit", "terminate"):
            name = {"enter": "enterInitializationMode", "exit": "exitInitializationMode",
                    "terminate": "terminate"}[kind]
            before = {"enter": ("instantiated",), "exit": ("init",),
                      "terminate": ("step", "failed")}[kind]
            r = inst.call(name)
            if self.state not in before:
                return self.refuse(r, name)
            if kind == "exit" and any(s >= ERROR for s, _ in r[2]):   # a parameter rejected
                return self.refuse(r, name)
            self.legal(r, name)
            self.built = self.built or kind == "exit"
            self.state = {"enter": "init", "exit": "step", "terminate": "terminated"}[kind]
        elif kind == "reset":
            self.legal(inst.call("reset"), "reset")
            self.state, self.t, self.built = "instantiated", 0.0, False
            self.values = {n: float(inst.vars[n].start) for n in self.inputs}
            self.params = self.start_params()
        elif kind == "set_input":
            name = self.inputs[call[1]]
            value = INPUTS.get(name, 1.0) if call[2] is None else call[2]
            r = inst.call("setReal", inst.vr(name), [value])
            if self.state in ("instantiated", "init", "step"):
                self.legal(r, f"setReal({name} = {value})")
                self.values[name] = value
            else:
                self.refuse(r, f"setReal({name})")
        elif kind == "set_param":
            if not self.param_names:
                return
            name = self.param_names[call[1] % len(self.param_names)]
            v = inst.vars[name]
            if v.type != "Real":
                return
            r = inst.call("setReal", inst.vr(name), [float(v.start) * call[2]])
            if self.state in ("instantiated", "init"):
                self.legal(r, f"setReal(parameter {name})")
                self.params[name] = float(v.start) * call[2]
            else:
                self.refuse(r, f"setReal(parameter {name}) after initialization")
        elif kind == "set_wrong":
            vr = {"output": inst.vr(self.outputs[0]), "unknown": [10 ** 6],
                  "type": inst.vr(self.inputs[0])}[call[1]]
            setter = "setInteger" if call[1] == "type" else "setReal"
            self.refuse(inst.call(setter, vr, [1]), f"{setter} of a wrong variable ({call[1]})")
        elif kind == "get":
            r = inst.call("getReal", inst.vr(*self.outputs))
            if self.state in GETTABLE:
                self.legal(r, "getReal(outputs)")
            else:
                self.refuse(r, "getReal")
        elif kind == "get_wrong":
            self.refuse(inst.call("getReal", [10 ** 6]), "getReal of an unknown reference")
        elif kind == "save":
            self.save(through_bytes=call[1])
        elif kind == "restore" and self.saved:
            self.restore(*self.saved[call[1] % len(self.saved)])
        elif kind == "step":
            self.step(call[1] * self.dt, self.t + call[2] * self.dt, call[2] != 0)
        elif kind == "steps":
            for _ in range(call[1]):
                self.step(self.dt, self.t, False)

    def knowledge(self) -> dict:
        gettable = self.state in GETTABLE
        outputs = self.inst.call("getReal", self.inst.vr(*self.outputs))[1] if gettable else None
        return dict(state=self.state, t=self.t, values=dict(self.values),
                    params=dict(self.params), built=self.built, outputs=outputs)

    def save(self, through_bytes: bool):
        inst = self.inst
        r = inst.get_fmu_state()
        self.legal(r, "getFMUstate")
        state = r[1]
        if through_bytes:
            data = inst.call("serializeFMUstate", state)
            self.legal(data, "serializeFMUstate")
            inst.call("freeFMUstate", state)
            state = inst.call("deSerializeFMUstate", data[1])[1]
        self.saved.append((state, self.knowledge()))

    def restore(self, state, known: dict):
        r = self.inst.call("setFMUstate", state)
        same = all(a == b or (a != a and b != b)   # NaN is NaN
                   for a, b in zip(known["params"].values(), self.params.values()))
        if known["built"] and not (self.built and same):
            self.counts["restore refused"] += 1
            return self.refuse(r, "setFMUstate of a state saved after exitInitializationMode "
                                  "into an instance not past it or with other parameters")
        self.legal(r, "setFMUstate")
        self.counts["restored"] += 1
        self.state, self.t, self.built = known["state"], known["t"], known["built"]
        self.values, self.params = dict(known["values"]), dict(known["params"])
        if known["outputs"] is not None:
            after = self.inst.call("getReal", self.inst.vr(*self.outputs))[1]
            self.expect(after == known["outputs"], "outputs of the saved state after the "
                                                   "restore", (known["outputs"], after))

    def free_states(self):
        for state, _ in self.saved:
            self.inst.call("freeFMUstate", state)

    def step(self, h, t, off_time):
        inst = self.inst
        if self.state != "step" or off_time or not (h > 0.0):
            return self.refuse(inst.call("doStep", t, h), f"doStep({t}, {h})", step=True)
        bad = [n for n, v in self.values.items() if not math.isfinite(v)]
        before = inst.call("getReal", inst.vr(*self.outputs))[1]
        r = inst.call("doStep", t, h)
        if bad:
            self.expect(r[0] == DISCARD and any(bad[0] in m for s, m in r[2] if s >= DISCARD),
                        f"doStep with {bad[0]} = {self.values[bad[0]]} is fmi2Discard naming it", r)
            self.counts["non-finite"] += 1
            after = inst.call("getReal", inst.vr(*self.outputs))[1]
            self.expect(after == before, "outputs unchanged after a discarded step", (before, after))
            return
        self.expect(r[0] in (OK, DISCARD), f"doStep({t}, {h}) with finite inputs is fmi2OK or "
                                           f"fmi2Discard (fmi2Fatal only for a broken component)", r)
        self.counts[r[0]] += 1
        if r[0] == OK:
            self.expect(not r[2], "an accepted step logs nothing", r)
            self.t += h
        else:
            self.expect(any(s == DISCARD for s, _ in r[2]), "a discarded step says why", r)
            self.state = "failed"


def main(seed_value: int, examples: int, trace: str, pairs: list[tuple[str, str]]):
    for fmu, unzip in pairs:
        fmi_checks.FRONT = has_front(fmu)
        probe = Instance(fmu, unzip, "shape")
        n_in, n_par = len(probe.names("input")), len(probe.names("parameter"))
        probe.call("freeInstance")
        counts = {OK: 0, DISCARD: 0, "non-finite": 0, "restored": 0, "restore refused": 0}

        @seed(seed_value)
        @settings(max_examples=examples, deadline=None, database=None,
                  suppress_health_check=list(HealthCheck))
        @given(calls=ops(n_in, n_par))
        def fuzz(calls):
            with open(trace, "w") as f:
                f.write(f"{fmu}\n{calls!r}\n")
            inst = Instance(fmu, unzip, "fuzz")
            try:
                model = Model(inst, counts)
                for call in calls:
                    model.run(call)
                if model.state != "fatal":
                    model.free_states()
            finally:
                status = inst.call("freeInstance")[0]
            assert status == OK, f"freeInstance answered {status}"

        fuzz()
        print(f"{fmu}: {examples} sequences ok; doSteps with finite inputs: {counts[OK]} "
              f"accepted, {counts[DISCARD]} discarded; {counts['non-finite']} with a non-finite "
              f"input discarded; {counts['restored']} states restored, "
              f"{counts['restore refused']} refused", flush=True)


if __name__ == "__main__":
    from drillcosim.cosim.master import init_numba_in_host
    init_numba_in_host()
    args = sys.argv[1:]
    main(int(args[0]), int(args[1]), args[2], list(zip(args[3::2], args[4::2])))

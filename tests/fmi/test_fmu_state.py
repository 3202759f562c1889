"""Saved FMU state of the five project FMUs, used through fmpy as an external master uses
them: each chapter's three FMUs coupled by the Gauss-Seidel loop of state_systems.py (the
master's scheme), so that every component's state moves with its neighbours' (the cases
are described there).

Rollback: the states saved at T1, the run to T2 recorded, the states restored, the run
to T2 again: every output is the same to the bit.  The same through fmi2SerializeFMUstate
/ fmi2DeSerializeFMUstate, and into fresh instances (same parameters, after
exitInitializationMode).  Control: one instance left fresh instead of restored gives other
outputs, so the comparison sees a state that is not restored.  Refusals: a state of
another FMU, of an instance of another structure or parameters, or unreadable bytes is
refused with fmi2Error and a log naming the difference.
"""
from __future__ import annotations

import ctypes
import gc
from pathlib import Path

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2FMUstate

from fmi_harness import ERROR, Instance, has_front
from state_systems import CASES, T1, T2, Coupled, fmpy_instance


def column(rows, comp):
    """Every output of ``comp`` over the rows, as one tuple per step."""
    return [r[comp] for r in rows]


@pytest.fixture(scope="module", params=list(CASES))
def case(request, project_fmus):
    """(system description, the fmpy opener, outputs from T1 to T2 of a run that saved at
    T1 and the states saved, serialized)."""
    open_ = fmpy_instance({model: u for model, (_, u) in project_fmus.items()})
    data = CASES[request.param](Path(next(iter(project_fmus.values()))[0]).parent)
    system = Coupled(data, open_, "first")
    system.run(T1)
    saved = system.save()
    rows = system.run(T2)
    serialized = system.serialize(saved)
    yield data, open_, rows, serialized
    system.free(saved)


def test_every_state_moves_between_t1_and_t2(case):
    data, _, rows, _ = case
    for comp in data["order"]:
        assert len(set(column(rows, comp))) == len(rows), f"{comp}: outputs repeat"
    if data["components"]["bitrock"]["parameters"]["doc_model"] == "delay":
        layer = [r["bitrock"][1][0] for r in rows]
        assert layer[0] == 1 and layer[-1] == 2, "the bit crosses into the second layer"


@pytest.mark.parametrize("how", ["in memory", "serialized"])
def test_rollback_repeats_every_output_to_the_bit(case, how):
    data, open_, rows, _ = case
    system = Coupled(data, open_, "rollback")
    system.run(T1)
    saved = system.save()
    first = system.run(T2)
    restored = saved if how == "in memory" else system.deserialize(system.serialize(saved))
    system.restore(restored)
    again = system.run(T2)
    system.free(saved, *([restored] if how == "serialized" else []))
    assert first == rows   # the scheme is deterministic: two runs from the start agree
    assert again == first


def test_a_state_continues_in_fresh_instances_and_only_the_restored_ones(case):
    data, open_, rows, serialized = case
    fresh = Coupled(data, open_, "fresh")
    restored = fresh.deserialize(serialized)
    fresh.restore(restored)
    again = fresh.run(T2)
    fresh.free(restored)
    assert again == rows
    for comp in data["order"]:   # control: one component not restored
        other = Coupled(data, open_, "control", start=T1)
        states = other.deserialize(serialized)
        other.restore(states, skip=(comp,))
        try:
            differs = other.run(T1 + other.h)[0][comp] != rows[0][comp]
        except FMICallException:   # refuses the step the first run took (fresh BhaLumped)
            differs = True
        other.free(states)
        assert differs, f"{comp} not restored gives the same outputs"


# --- refusals ---------------------------------------------------------------------------

def started(project_fmus, model: str, name: str, params: dict | None = None) -> Instance:
    fmu, unzip = project_fmus[model]
    inst = Instance(fmu, unzip, name)
    inst.call("setupExperiment", None, 0.0)
    inst.call("enterInitializationMode")
    for key, value in (params or {}).items():
        setter = "setString" if isinstance(value, str) else "setReal"
        inst.call(setter, inst.vr(key), [value])
    assert inst.call("exitInitializationMode")[0] == 0
    return inst


def refused_naming(inst: Instance, state, *words: str) -> list[str]:
    """setFMUstate(state) answered fmi2Error with an error log naming ``words``; the log."""
    status, _, log = inst.call("setFMUstate", state)
    messages = [m for s, m in log if s == ERROR]
    assert status == ERROR and messages, (status, log)
    assert all(w in messages[0] for w in words), messages
    return messages


def test_a_state_of_another_fmu_is_refused(project_fmus):
    pipe = started(project_fmus, "DrillPipe", "pipe")
    bitrock = started(project_fmus, "BitRock", "bitrock")
    data = pipe.fmu.serializeFMUstate(pipe.fmu.getFMUstate())
    state = bitrock.fmu.deSerializeFMUstate(data)
    refused_naming(bitrock, state, "DrillPipe", "BitRock", "nothing was restored")


@pytest.mark.parametrize("model, change, words", [
    ("DrillPipe", {"L": 500.0}, ("structure", "alpha_a")),
    ("BhaAst", {"model": "BM"}, ("structure", "model", "'AST'", "'BM'")),
    ("BitRock", {"doc_model": "delay"}, ("structure", "doc_model")),
    ("LumpedPipe", {"C_p": 1000.0}, ("fixed parameters differ", "C_p")),
])
def test_a_state_of_another_structure_or_other_parameters_is_refused(project_fmus, model,
                                                                     change, words):
    saved_by = started(project_fmus, model, "saved_by")
    data = saved_by.fmu.serializeFMUstate(saved_by.fmu.getFMUstate())
    other = started(project_fmus, model, "other", change)
    refused_naming(other, other.fmu.deSerializeFMUstate(data), *words)
    same = started(project_fmus, model, "same")
    assert same.call("setFMUstate", same.fmu.deSerializeFMUstate(data))[0] == 0


def test_a_state_saved_after_initialization_needs_an_initialized_instance(project_fmus):
    saved_by = started(project_fmus, "BhaAst", "saved_by")
    data = saved_by.fmu.serializeFMUstate(saved_by.fmu.getFMUstate())
    fmu, unzip = project_fmus["BhaAst"]
    fresh = Instance(fmu, unzip, "fresh")
    refused_naming(fresh, fresh.fmu.deSerializeFMUstate(data), "after fmi2ExitInitializationMode")


@pytest.mark.parametrize("model, key, value", [
    ("LumpedPipe", "theta_init", 0.5), ("BhaLumped", "V_b_init", 0.01), ("BitRock", "mu", 0.8),
])
def test_a_state_saved_in_initialization_mode_restores_into_an_instance_in_any_state(
        project_fmus, model, key, value):
    """Before exitInitializationMode no parameter is fixed, so such a state restores into
    an instance in any state (FMI 2.0 sec. 4.2.4 allows fmi2SetFMUstate in each): a fresh
    one, one reset after its own initialization mode, one in initialization mode with other
    parameter values, one past exitInitializationMode.  Each is back in initialization mode
    with the saved parameter (``key``), reads the saved outputs and leaves it normally."""
    fmu, unzip = project_fmus[model]
    saved_by = Instance(fmu, unzip, "saved_by")
    saved_by.call("setupExperiment", None, 0.0)
    saved_by.call("enterInitializationMode")
    assert saved_by.call("setReal", saved_by.vr(key), [value])[0] == 0
    outputs = saved_by.vr(*saved_by.names("output"))
    expected = saved_by.call("getReal", outputs)[1]
    data = saved_by.fmu.serializeFMUstate(saved_by.fmu.getFMUstate())
    reset = Instance(fmu, unzip, "reset")
    reset.call("setupExperiment", None, 0.0)
    reset.call("enterInitializationMode")
    reset.call("reset")
    other = Instance(fmu, unzip, "other")
    other.call("setupExperiment", None, 0.0)
    other.call("enterInitializationMode")
    targets = {"fresh": Instance(fmu, unzip, "fresh"), "reset": reset, "other": other,
               "past initialization": started(project_fmus, model, "past")}
    assert other.call("getReal", outputs)[1] != expected, "the parameter changes no output"
    for name, inst in targets.items():
        status, _, log = inst.call("setFMUstate", inst.fmu.deSerializeFMUstate(data))
        assert status == 0 and not any(s >= ERROR for s, _ in log), (name, log)
        assert inst.call("getReal", outputs)[1] == expected, name
        assert inst.call("getReal", inst.vr(key))[1] == [value], name
        assert inst.call("exitInitializationMode")[0] == 0, name
        assert inst.call("getReal", outputs)[1] == expected, name


@pytest.mark.parametrize("damage, words", [
    (lambda b: b[:-3], ("cannot be read",)),
    (lambda b: b"not a state" + b, ("cannot be read", "does not start with")),
    (lambda b: b[:21] + b"\x02" + b[22:], ("cannot be read", "format version 2")),
])
def test_unreadable_bytes_are_refused_and_a_good_state_still_restores(project_fmus, damage, words):
    inst = started(project_fmus, "BitRock", "bitrock")
    good = inst.fmu.getFMUstate()
    data = inst.fmu.serializeFMUstate(good)
    refused_naming(inst, inst.fmu.deSerializeFMUstate(damage(bytes(data))), *words)
    assert inst.call("setFMUstate", good)[0] == 0   # out of the error state again
    assert inst.call("doStep", 0.0, 1e-3)[0] == 0


def test_get_fmu_state_into_a_handed_out_state_replaces_it(project_fmus):
    """FMI 2.0 sec. 2.1.8: fmi2GetFMUstate with *FMUstate a state handed out before stores
    the new state in its place (the front frees the old one, which pythonfmu alone would
    leak); fmi2FreeFMUstate returns NULL in *FMUstate."""
    if not has_front(project_fmus["LumpedPipe"][0]):
        pytest.skip("an FMU without the front keeps pythonfmu's answer")
    inst = started(project_fmus, "LumpedPipe", "reuse")
    dll, c = inst.fmu.dll, inst.fmu.component

    def alive():
        gc.collect()
        return sum(type(o).__name__ == "SavedState" for o in gc.get_objects())

    state = fmi2FMUstate()
    assert dll.fmi2GetFMUstate(c, ctypes.byref(state)) == 0
    before = alive()
    for _ in range(20):
        assert dll.fmi2GetFMUstate(c, ctypes.byref(state)) == 0
    assert alive() == before
    assert inst.call("setFMUstate", state)[0] == 0
    assert dll.fmi2FreeFMUstate(c, ctypes.byref(state)) == 0
    assert state.value is None and alive() == before - 1

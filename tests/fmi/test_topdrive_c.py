"""A rig controller that is not a Python FMU: TopDriveC.fmu (topdrive.c), in the loop with
the project's Python FMUs under the project's master.

- Alone through fmpy it gives, bit for bit, what :func:`reference` (the project's Python
  top drive, fmus/rig, an independent implementation of the same equations) gives, for each controller, with and without saturation and for
  whole and fractional communication steps: both evaluate the same IEEE-754 double
  operations (+, -, *, /, fabs, copysign; each rounded once, correctly) in the same
  order, and the C code is compiled without -ffast-math and without FMA contraction, so
  there is no source of a difference, not even round-off.
- It answers fmi2Error for a call in the wrong state and for a step it does not take.
- In a chapter-5 drill string (DrillPipe, BitRock, BhaAst) it drives the pipe's surface
  speed: as the gains grow, its speed follows the set-point and the run approaches the
  run with the speed prescribed.
- With the project's Python TopDrive (fmus/rig/) the same run gives the same records.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract
from fmpy.validation import validate_fmu

from drillcosim.cosim.fmi_shim import compiler
from drillcosim.cosim.master import simulate
from drillcosim.presets import chapter5
from drillcosim.systems.chapter5 import system_description, write_system_file
from fmi_harness import DISCARD, ERROR, OK, Instance
from topdrive_c import VARIABLES, build_topdrive_fmu

DEFAULTS = {name: start for name, _, causality, start, _ in VARIABLES if causality != "output"}
VR = {name: [vr] for vr, (name, *_) in enumerate(VARIABLES)}


@pytest.fixture(scope="module")
def topdrive_fmu(tmp_path_factory):
    if compiler() is None:
        pytest.skip("no C compiler: drillcosim.cosim.fmi_shim.compiler() found neither $CC, "
                    "cc nor gcc, or this is not x86-64 Linux")
    return str(build_topdrive_fmu(tmp_path_factory.mktemp("topdrive_c")))


@pytest.fixture(scope="module")
def unzipped(topdrive_fmu):
    return extract(topdrive_fmu)


def reference(params: dict, T_0, Omega_set, h: float):
    """(Omega_0, T_m, saturated) after each communication step h, the inputs of step n
    being T_0[n], Omega_set[n]: the project's own top drive (fmus/rig: its kernel, written
    independently of topdrive.c, and the sub-steps of fmus/common/substeps.py)."""
    from drillcosim.fmus.rig.slave import TopDriveComponent
    component = TopDriveComponent({**DEFAULTS, **params})
    out = []
    for n, (T0, Ws) in enumerate(zip(T_0.tolist(), Omega_set.tolist())):
        ok, message = component.step(n * h, h, np.array([T0, Ws]))
        assert ok, message
        out.append((component.y[0], component.y[1], int(component.y[2])))
    return np.array(out)


def run_alone(fmu, unzipped, params: dict, T_0, Omega_set, h: float):
    """The FMU stepped through fmpy with the given inputs per step: rows as reference()."""
    inst = Instance(fmu, unzipped)
    reals = {k: float(v) for k, v in params.items() if k != "controller"}
    assert inst.call("setupExperiment", None, 0.0)[0] == OK
    assert inst.call("setReal", inst.vr(*reals), list(reals.values()))[0] == OK
    if "controller" in params:
        assert inst.call("setString", inst.vr("controller"), [params["controller"]])[0] == OK
    for call in ("enterInitializationMode", "exitInitializationMode"):
        assert inst.call(call)[0] == OK
    rows, inputs, outputs = [], inst.vr("T_0", "Omega_set"), inst.vr("Omega_0", "T_m")
    for n, (T0, Ws) in enumerate(zip(T_0.tolist(), Omega_set.tolist())):
        assert inst.call("setReal", inputs, [T0, Ws])[0] == OK
        status, _, log = inst.call("doStep", n * h, h)
        assert status == OK, log
        rows.append((*inst.call("getReal", outputs)[1], inst.call("getInteger", inst.vr("saturated"))[1][0]))
    inst.call("terminate")
    inst.fmu.freeInstance()
    return np.array(rows)


def test_fmu_passes_fmpy_validation_and_reads_its_start_values(topdrive_fmu, unzipped):
    assert validate_fmu(topdrive_fmu) == []
    inst = Instance(topdrive_fmu, unzipped)
    inst.call("setupExperiment", None, 0.0)
    inst.call("enterInitializationMode")
    reals = [n for n, t, c, _, _ in VARIABLES if t == "Real" and c != "output"]
    assert inst.call("getReal", inst.vr(*reals))[1] == [DEFAULTS[n] for n in reals]
    assert inst.call("getString", inst.vr("controller"))[1] == [b"stiff"]
    # before the first step: the initial speed, the steady torque, no saturation
    assert inst.call("getReal", inst.vr("Omega_0", "T_m"))[1] == [DEFAULTS["Omega_init"],
                                                                   DEFAULTS["T0_init"]]
    inst.fmu.freeInstance()


# Inputs of the comparison: a surface torque that swings around T_C by up to 40 % and a
# set-point step.
N_STEPS = 300
T_C = 2.0e4


def inputs(n: int, h: float):
    t = np.arange(n) * h
    T_0 = T_C * (1.0 + 0.3 * np.sin(2 * np.pi * 3.0 * t) + 0.1 * np.sin(2 * np.pi * 17.0 * t))
    Omega_set = np.where(t < 0.05, 2 * np.pi, 2 * np.pi + 0.5)
    return T_0, Omega_set


@pytest.mark.parametrize("controller, gains", [
    ("stiff", {}), ("softtorque", {"kp": 1500.0, "ki": 2.0e4}), ("ztorque", {"kp": 1500.0, "ki": 2.0e4})])
@pytest.mark.parametrize("saturating", [False, True], ids=["free", "saturating"])
@pytest.mark.parametrize("h", [1e-3, 5e-3, 2.5e-3], ids=["dt", "5dt", "2.5dt"])
def test_fmu_alone_equals_the_equations_bit_for_bit(topdrive_fmu, unzipped, controller, gains,
                                                     saturating, h):
    """Saturating: T_max halfway between the steady torque T_C and the largest motor torque
    of the run without a limit, so the clamp engages and the run starts outside it."""
    params = {"controller": controller, "T_max": 1e7, "T0_init": T_C, "tau_f": 0.05, **gains}
    T_0, Omega_set = inputs(N_STEPS if h == 1e-3 else N_STEPS // 2, h)
    if saturating:
        peak = np.abs(reference(params, T_0, Omega_set, h)[:, 1]).max()
        assert peak > T_C
        params["T_max"] = T_C + 0.5 * (peak - T_C)
    got = run_alone(topdrive_fmu, unzipped, params, T_0, Omega_set, h)
    want = reference(params, T_0, Omega_set, h)
    np.testing.assert_array_equal(got, want)
    saturated = got[:, 2]
    if saturating:   # saturated, and out of it again
        assert saturated.any() and not saturated.all()
        assert np.abs(got[:, 1]).max() == params["T_max"]
    else:
        assert not saturated.any()


def test_ztorque_differs_from_stiff_with_the_same_gains(topdrive_fmu, unzipped):
    """The Z-Torque command term is not dead code: same gains, other speeds."""
    T_0, Omega_set = inputs(N_STEPS, 1e-3)
    runs = [run_alone(topdrive_fmu, unzipped, {"controller": c, "T0_init": T_C, "tau_f": 0.05},
                      T_0, Omega_set, 1e-3) for c in ("stiff", "ztorque")]
    assert np.abs(runs[0][:, 0] - runs[1][:, 0]).max() > 0.0


def test_calls_in_the_wrong_state_and_refused_steps_answer_error(topdrive_fmu, unzipped):
    def fresh(initialized=True):
        inst = Instance(topdrive_fmu, unzipped)
        if initialized:
            for call in (("setupExperiment", None, 0.0), ("enterInitializationMode",),
                         ("exitInitializationMode",)):
                assert inst.call(*call)[0] == OK
        return inst

    def refused(inst, *call):
        status, _, log = inst.call(*call)
        assert status == ERROR and any(s == ERROR for s, _ in log), (call, status, log)
        # the error state: a step is refused, a get still answers, reset starts over
        assert inst.call("doStep", 0.0, 1e-3)[0] == ERROR
        assert inst.call("getReal", inst.vr("Omega_0"))[0] == OK
        assert inst.call("reset")[0] == OK
        assert inst.call("setupExperiment", None, 0.0)[0] == OK
        inst.fmu.freeInstance()

    refused(fresh(False), "doStep", 0.0, 1e-3)                  # not initialized
    refused(fresh(False), "exitInitializationMode")
    refused(fresh(), "enterInitializationMode")                 # twice
    refused(fresh(), "setupExperiment", None, 0.0)
    refused(fresh(), "setReal", VR["kp"], [1.0])   # fixed after initialization
    refused(fresh(), "setString", VR["controller"], ["ztorque"])
    refused(fresh(), "setReal", VR["Omega_0"], [1.0])   # an output
    refused(fresh(), "doStep", 0.0, 0.0)                        # h <= 0
    refused(fresh(), "doStep", 0.0, 1e-6 * 1e-3 * 0.99)         # below 1e-6 dt
    refused(fresh(), "doStep", 0.5, 1e-3)                       # off the FMU's time
    inst = fresh(False)
    assert inst.call("getReal", inst.vr("Omega_0"))[0] == ERROR   # no get before init
    inst = fresh(False)
    refused(inst, "setString", inst.vr("controller"), ["pid"])
    inst = fresh(False)
    inst.call("setupExperiment", None, 0.0)
    inst.call("setReal", inst.vr("dt"), [-1.0])
    inst.call("enterInitializationMode")
    refused(inst, "exitInitializationMode")                     # dt <= 0
    inst = fresh()
    assert inst.call("terminate")[0] == OK
    refused(inst, "doStep", 0.0, 1e-3)                          # after terminate
    # the smallest step is taken; a NaN input is fmi2Discard, the state kept, then terminate
    inst = fresh()
    assert inst.call("doStep", 0.0, 1e-9)[0] == OK
    before = inst.call("getReal", inst.vr("Omega_0", "T_m"))[1]
    inst.call("setReal", inst.vr("T_0"), [math.nan])
    assert inst.call("doStep", 1e-9, 1e-3)[0] == DISCARD
    assert inst.call("getReal", inst.vr("Omega_0", "T_m"))[1] == before
    assert inst.call("terminate")[0] == OK
    inst.fmu.freeInstance()


# --- in the loop with the chapter-5 drill string ---------------------------------------

L_PIPE = 700.0
"""Chosen (one of the thesis's lengths, Sec. 5.4): the torsional wave (c_t ~ 3130 m/s)
travels to the surface and back in ~0.45 s, so a change of the surface speed reaches the
bit within the 0.5 s run."""
T_END = 0.5


def drill_string(fmu_dir, t_end=T_END) -> dict:
    """The chapter-5 AST description with the speed Omega_0 prescribed (the rig input)."""
    return system_description(chapter5(model="AST", L=L_PIPE), fmu_dir, t_end)


def with_topdrive(data: dict, fmu, params: dict) -> dict:
    """``data`` with the top drive ``fmu`` driving the pipe: pipe.T_0 -> topdrive.T_0,
    topdrive.Omega_0 -> pipe.Omega_0, the top drive first in the Gauss-Seidel order; it
    starts in the steady state of the description (speed and surface torque)."""
    data = {**data, "components": {k: {**v, "parameters": dict(v["parameters"])}
                                   for k, v in data["components"].items()}}
    pipe = data["components"]["pipe"]["parameters"]
    Omega_set = pipe.pop("Omega_0")   # now an input fed by the connection
    data["components"]["topdrive"] = {"fmu": str(fmu), "parameters": {
        "Omega_set": Omega_set, "Omega_init": pipe["Omega_ss"], "T0_init": pipe["T0_ss"],
        "dt": data["macro_step"], **params}}
    data["connections"] = [*data["connections"], ["pipe.T_0", "topdrive.T_0"],
                           ["topdrive.Omega_0", "pipe.Omega_0"]]
    data["order"] = ["topdrive", *data["order"]]
    data["outputs"] = [*data["outputs"], "topdrive.Omega_0", "topdrive.T_m", "topdrive.saturated"]
    return data


def run(data: dict, path: Path):
    """The description written as a system file and run by the project's master."""
    result = simulate(write_system_file(data, path))
    assert result.status == "ok", result.message
    return result


@pytest.fixture(scope="module")
def fmu_dir(project_fmus):
    return Path(project_fmus["DrillPipe"][0]).parent


@pytest.fixture(scope="module")
def prescribed(fmu_dir, tmp_path_factory):
    return run(drill_string(fmu_dir), tmp_path_factory.mktemp("prescribed") / "prescribed.toml")


GAINS = (1e5, 1e6, 1e7)
KI_PER_KP = 10.0   # 1/s


def test_stiff_topdrive_in_the_loop_approaches_the_prescribed_speed(topdrive_fmu, fmu_dir,
                                                                     prescribed, tmp_path):
    """Speed deviation: the top drive's speed error from a surface torque change dT obeys
    J e'' + kp e' + ki e = -dT' (the PI loop).  For kp^2 > 4 J ki (overdamped, true for
    these gains) the impulse response of e(dT), s / (J s^2 + kp s + ki), changes sign once,
    and its integral of |.| is 2 max_t g(t) <= 2 / sqrt(kp^2 - 4 J ki), g the response to
    a unit step; so |Omega_0 - Omega_set| <= 2 max |T_0 - T0_init| / sqrt(kp^2 - 4 J ki).
    The backward-Euler step only adds damping.  In the pipe, the top drive is an end
    impedance ~kp against the pipe's Z_t ~ 300 N m s/rad: the reflected wave differs from
    the fixed end's by O(Z_t / kp), so the difference in the bit speed from the
    prescribed-speed run falls ~10x per decade of the gains once the top drive's own time
    constant J / kp (20 ms at kp = 1e5) is short against the ~50 ms that the changed wave
    has been at the bit by the end of the run; asserted: at least 5x per decade."""
    data = drill_string(fmu_dir)
    J = DEFAULTS["J_td"]
    diffs = []
    for kp in GAINS:
        ki = KI_PER_KP * kp
        assert kp * kp > 4 * J * ki
        r = run(with_topdrive(data, topdrive_fmu, {"controller": "stiff", "kp": kp, "ki": ki,
                                                   "T_max": 1e7}), tmp_path / f"kp{kp:g}.toml")
        np.testing.assert_array_equal(r.time, prescribed.time)
        v = r.values
        assert not v["topdrive.saturated"].any()
        T0_init = data["components"]["pipe"]["parameters"]["T0_ss"]
        Omega_set = data["components"]["pipe"]["parameters"]["Omega_0"]
        dT = np.abs(v["pipe.T_0"] - T0_init).max()
        assert dT > 0.0   # the torsional wave has reached the surface
        bound = 2 * dT / math.sqrt(kp * kp - 4 * J * ki)
        assert np.abs(v["topdrive.Omega_0"] - Omega_set).max() <= bound
        diffs.append(np.abs(v["bha.Omega_b"] - prescribed.values["bha.Omega_b"]).max())
    assert diffs[-1] > 0.0, "the top drive's speed changes must reach the bit"
    for coarse, fine in zip(diffs, diffs[1:]):
        assert fine <= 0.2 * coarse, diffs


# --- against the project's Python TopDrive ---------------------------------------------

def python_topdrive_script() -> Path:
    from drillcosim.cosim.build import FMUS_PACKAGE
    return FMUS_PACKAGE / "rig" / "slave.py"


ROUND_OFF = 1e-12
"""Relative to each signal's largest magnitude.  Chosen: the two implement the same
operations in the same order, so they agree bit for bit unless the Python one's compiler
fuses or reorders an operation (numba without fastmath does neither); each such
difference is one rounding, 1.1e-16 relative, and the drill string, stable over the
500 steps of the run, adds them up at most linearly: 500 * 1.1e-16 = 5.6e-14, with a
margin for the amplification of the stiff loop's cancellation (J W against dt kp Wc)."""


@pytest.mark.parametrize("controller, gains", [("stiff", {}),
                                               ("softtorque", {"kp": 1500.0, "ki": 2.0e4}),
                                               ("ztorque", {"kp": 1500.0, "ki": 2.0e4})])
def test_c_and_python_topdrive_give_the_same_records(topdrive_fmu, fmu_dir, tmp_path,
                                                      controller, gains):
    from drillcosim.cosim.build import build_fmu
    python_fmu = build_fmu(python_topdrive_script(), tmp_path)
    data = drill_string(fmu_dir)
    # every parameter given, so neither FMU's own defaults enter
    shared = {n: start for n, _, causality, start, _ in VARIABLES
              if causality == "parameter" and n in ("J_td", "kp", "ki", "T_max", "tau_f")}
    params = {**shared, "controller": controller, "Z": chapter5(model="AST", L=L_PIPE).pipe.Z_t,
              **gains}
    runs = [run(with_topdrive(data, fmu, params), tmp_path / f"{name}.toml")
            for name, fmu in (("c", topdrive_fmu), ("python", python_fmu))]
    np.testing.assert_array_equal(runs[0].time, runs[1].time)
    assert runs[0].values.keys() == runs[1].values.keys()
    for name, c_values in runs[0].values.items():
        scale = max(np.abs(c_values).max(), np.finfo(float).tiny)
        np.testing.assert_allclose(runs[1].values[name], c_values, rtol=0,
                                   atol=ROUND_OFF * scale, err_msg=name)

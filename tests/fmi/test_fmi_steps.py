"""Communication steps through fmpy on the five built project FMUs: each declares its
default experiment and completes fmpy's default run; steps of 0.7, 1.5 and 2.5 internal
steps give the stepper adapter's results for the same steps bit for bit; a step <= 0 or
below the FMU's shortest is refused with fmi2Error and a message naming the range."""
import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from drillcosim.fmus.bha_ast.lumped_slave import BhaLumped
from drillcosim.fmus.bha_ast.slave import BhaAst
from drillcosim.fmus.bitrock.slave import BitRock
from drillcosim.fmus.common.substeps import MIN_STEP_FRACTION
from drillcosim.fmus.drillpipe.lumped_slave import LumpedPipe
from drillcosim.fmus.drillpipe.slave import DrillPipe
from drillcosim.fmus.rig.drawworks_slave import Drawworks
from drillcosim.fmus.rig.slave import TopDrive
from fmi_checks import INPUTS, started
from fmi_harness import ERROR, OK

SLAVES = {"DrillPipe": DrillPipe, "BitRock": BitRock, "BhaAst": BhaAst,
          "LumpedPipe": LumpedPipe, "BhaLumped": BhaLumped, "TopDrive": TopDrive,
          "Drawworks": Drawworks}
N_STEPS = 40


def internal_step(fmu: str) -> float:
    """The FMU's default internal step: its dt parameter (DrillPipe: the PDE step), or for
    the lumped pipe, which has none, the step its default experiment declares."""
    md = read_model_description(fmu)
    dt = {v.name: v.start for v in md.modelVariables}.get("dt")
    return float(dt) if dt is not None else float(md.defaultExperiment.stepSize)


@pytest.mark.parametrize("model", SLAVES)
def test_the_default_experiment_is_declared_and_runs_in_fmpy(project_fmus, model):
    fmu = project_fmus[model][0]
    experiment = read_model_description(fmu).defaultExperiment
    assert float(experiment.startTime) == 0.0 and float(experiment.stopTime) > 0.0
    if model != "LumpedPipe":
        assert float(experiment.stepSize) == internal_step(fmu)
    result = fmpy.simulate_fmu(fmu)   # fmpy's defaults: no start values, no inputs
    assert result["time"][-1] == float(experiment.stopTime)
    assert all(np.all(np.isfinite(result[name])) for name in result.dtype.names)


@pytest.mark.parametrize("ratio", [0.7, 1.5, 2.5])
@pytest.mark.parametrize("model", SLAVES)
def test_any_step_runs_and_gives_the_stepper_results(project_fmus, adapter, model, ratio):
    """fmpy steps t_{n+1} - t_n (a few ulp off ratio * dt); the adapter built here, with the
    same parameters and inputs and driven with the same steps, gives the same bits."""
    fmu = project_fmus[model][0]
    h = ratio * internal_step(fmu)
    inputs = {n: v for n, v in INPUTS.items()
              if n in {v.name for v in SLAVES[model].variables if v.causality == "input"}}
    result = fmpy.simulate_fmu(fmu, stop_time=N_STEPS * h, output_interval=h,
                               start_values=inputs)
    steps = np.diff(result["time"])
    assert len(steps) == N_STEPS and np.allclose(steps, h, rtol=1e-12, atol=0)
    comp, u = adapter(SLAVES[model], inputs)
    rows, t = [], 0.0
    for step in steps.tolist():
        assert comp.step(t, step, u) == (True, "")
        rows.append(comp.y.copy())
        t += step
    fmu_rows = np.column_stack([result[name] for name in comp.outputs])[1:]
    np.testing.assert_array_equal(fmu_rows, np.array(rows))


@pytest.mark.parametrize("model", SLAVES)
def test_steps_outside_the_range_are_refused_with_fmi2error(project_fmus, model):
    fmu, unzip = project_fmus[model]
    dt = internal_step(fmu)
    shortest = 0.0 if model == "LumpedPipe" else MIN_STEP_FRACTION * dt
    allowed = "(0, inf) s" if model == "LumpedPipe" else f"[{shortest!r}, inf) s"
    bad = [0.0, -dt] + ([0.5 * shortest] if shortest else [])
    for h in bad:
        inst, _ = started(fmu, unzip)
        status, _, log = inst.call("doStep", 0.0, h)
        assert status == ERROR, (h, status, log)
        assert any(s == ERROR and f"communicationStepSize = {h!r} s is outside the allowed "
                   f"range {allowed}" in m for s, m in log), log
        inst.call("freeInstance")
    inst, _ = started(fmu, unzip)
    assert inst.call("doStep", 0.0, shortest or 1e-12 * dt)[0] == OK
    inst.call("freeInstance")


def test_fmpy_raises_fmi2error_for_a_step_below_the_shortest(project_fmus):
    """What fmpy reports to its caller: an FMICallException with status 3 (fmi2Error)."""
    fmu = project_fmus["DrillPipe"][0]
    with pytest.raises(FMICallException) as err:
        fmpy.simulate_fmu(fmu, stop_time=1e-3, output_interval=0.5 * MIN_STEP_FRACTION * 1e-3)
    assert err.value.status == ERROR

"""Every project FMU answers FMI 2.0's state machine (fmi_checks.py, one subprocess per FMU,
so that a crash of the host is a failed test): wrong-state and wrong-variable calls refused
(fmi2Error) and the instance freeable; NaN / inf inputs discarded with the state unchanged;
steps off the FMU's time or after terminate refused; the saved-state calls answered in
every state but fmi2Fatal's."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from drillcosim.cosim.fmi_shim import compiler
from fmi_harness import has_front

HERE = Path(__file__).parent
MODELS = ("DrillPipe", "BitRock", "BhaAst", "LumpedPipe", "BhaLumped", "TopDrive", "Drawworks")


@pytest.fixture(scope="module")
def results(project_fmus):
    """{model: {check: None or failure}} from one run of fmi_checks.py per FMU."""
    out = {}
    for model, (fmu, unzip) in project_fmus.items():
        proc = subprocess.run([sys.executable, str(HERE / "fmi_checks.py"), fmu, unzip],
                              cwd=HERE, capture_output=True, text=True, timeout=600)
        if proc.returncode != 0:
            crash = f"host exited with {proc.returncode}: {proc.stderr[-2000:]}"
            out[model] = dict.fromkeys(("state", "inputs", "time", "saved_state"), crash)
        else:
            out[model] = json.loads(proc.stdout.strip().splitlines()[-1])
    return out


def test_every_project_fmu_is_checked(results):
    assert sorted(results) == sorted(MODELS)


@pytest.mark.skipif(compiler() is None, reason="no C compiler: FMUs keep pythonfmu's binary")
def test_the_project_fmus_answer_through_the_front(project_fmus):
    """With a C compiler the checks below hold fmi2Error as the answer of a refused call."""
    assert {m: has_front(fmu) for m, (fmu, _) in project_fmus.items()} == dict.fromkeys(MODELS, True)


@pytest.mark.parametrize("model", MODELS)
def test_wrong_state_and_wrong_variable_calls_are_refused_and_the_instance_freeable(results, model):
    assert results[model]["state"] is None, results[model]["state"]


@pytest.mark.parametrize("model", MODELS)
def test_non_finite_inputs_are_discarded_with_the_state_unchanged(results, model):
    assert results[model]["inputs"] is None, results[model]["inputs"]


@pytest.mark.parametrize("model", MODELS)
def test_steps_off_the_fmu_time_or_after_terminate_are_refused(results, model):
    assert results[model]["time"] is None, results[model]["time"]


@pytest.mark.parametrize("model", MODELS)
def test_saved_state_calls_are_answered_in_every_state_but_fatal(results, model):
    assert results[model]["saved_state"] is None, results[model]["saved_state"]

"""The monolithic chapter-5 solver with a top drive against the co-simulation of the same
system (TopDrive.fmu ahead of the pipe): at macro step = PDE step both run the same
kernels in the same order, so they agree bit for bit."""
import numpy as np
import pytest

from drillcosim.fmus.common.validation import ParameterError
from drillcosim.presets import chapter5
from drillcosim.solvers.chapter5 import TOPDRIVE_COLUMNS, initial_model, simulate

# chosen: one period 2 pi / omega_s = 2.06 s of the string's stick-slip mode, so the
# controller's response to the start's perturbation enters the comparison
T_END = 2.1


@pytest.mark.parametrize("model", ["BM", "AST"])
@pytest.mark.parametrize("controller", ["stiff", "softtorque", "ztorque"])
def test_monolithic_topdrive_equals_cosimulation(topdrive_parity, controller, model):
    s = chapter5(model=model)
    ref = topdrive_parity(s, {"controller": controller}, T_END)
    # the top drive answers the string: its speed leaves the set-point
    assert np.ptp(ref.values["topdrive.Omega_0"]) > 0.0


def test_set_point_and_recording_every(rig_fmus):
    """A changed set-point reaches the loop, and recording every 10 steps keeps the rows of
    the full record."""
    s = chapter5(model="AST")
    topdrive = {"controller": "softtorque", "Omega_set": 1.1 * s.rig.Omega_0}
    full = simulate(initial_model(s, topdrive=topdrive), 1.0)
    sparse = simulate(initial_model(s, topdrive=topdrive), 1.0, dt_out=0.01)
    for name in TOPDRIVE_COLUMNS + ("pipe.T_0",):
        np.testing.assert_array_equal(sparse.values[name], full.values[name][::10], err_msg=name)
    assert full.values["topdrive.Omega_0"][-1] > s.rig.Omega_0


def test_topdrive_step_other_than_the_pipes_is_refused():
    s = chapter5(model="BM")
    with pytest.raises(ParameterError, match="dt"):
        initial_model(s, topdrive={"dt": 2.0 * s.pipe.dt})

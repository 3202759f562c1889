from pathlib import Path

import numpy as np
import pytest

from drillcosim.cosim.build import build_all, build_fmu
from drillcosim.cosim.master import simulate as cosimulate
from drillcosim.cosim.system import parse_system
from drillcosim.solvers.chapter5 import COLUMNS, TOPDRIVE_COLUMNS, initial_model, simulate
from drillcosim.systems.chapter5 import system_description


@pytest.fixture(scope="session")
def rig_fmus(tmp_path_factory):
    """The component FMUs (the rig's included) and the test's harmonic source, built once."""
    out = tmp_path_factory.mktemp("rig_fmus")
    build_all(out)
    build_fmu(Path(__file__).parent / "harmonic_source.py", out)
    return out



@pytest.fixture
def topdrive_parity(rig_fmus):
    """check(system, topdrive, t_end): the chapter-5 co-simulation of ``system`` with
    TopDrive.fmu ahead of the pipe equals the monolithic solver with the same top drive bit
    for bit (every recorded signal); returns the monolithic run."""
    def check(system, topdrive, t_end):
        data = system_description(system, rig_fmus, t_end, outputs=COLUMNS, topdrive=topdrive)
        ours = cosimulate(parse_system(data))
        ref = simulate(initial_model(system, topdrive=topdrive), t_end)
        assert ours.ok and ref.ok, ours.message
        np.testing.assert_array_equal(ours.time, ref.time)
        for name in COLUMNS + TOPDRIVE_COLUMNS:
            np.testing.assert_array_equal(ours.values[name], ref.values[name], err_msg=name)
        return ref
    return check

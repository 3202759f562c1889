"""Built toy FMUs: fmpy validate, units, start values, copies outside the repo, two
instances in one process, reset."""
import json
import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from drillcosim.cosim.build import BuildError, build_all, build_fmu, unit_exponents
from drillcosim.cosim.master import init_numba_in_host
from toy_mass import mass_substeps

REPO = Path(__file__).resolve().parents[2]


def test_built_fmus_pass_fmpy_validate(toy_fmus):
    for fmu in toy_fmus.values():
        assert validate_fmu(str(fmu)) == []


def test_pythonfmu_output_as_built_fails_validation(tmp_path):
    """Why the post-processing exists: pythonfmu 0.7 alone leaves out InitialUnknowns."""
    from pythonfmu.builder import FmuBuilder
    script = tmp_path / "plain.py"
    script.write_text(textwrap.dedent("""
        from pythonfmu import Fmi2Slave, Fmi2Causality, Real
        class Plain(Fmi2Slave):
            def __init__(self, **kwargs):
                super().__init__(**kwargs)
                self.y = 0.0
                self.register_variable(Real("y", causality=Fmi2Causality.output))
            def do_step(self, t, dt):
                return True
    """))
    fmu = FmuBuilder.build_FMU(script, dest=tmp_path)
    sys.modules.pop("plain", None)
    assert any("InitialUnknowns" in p for p in validate_fmu(str(fmu)))


def test_model_description_carries_units_structure_and_exact_starts(tmp_path):
    script = tmp_path / "exact_start.py"
    script.write_text(textwrap.dedent("""
        from drillcosim.fmus.common.fmi import SteppedSlave, Var
        class ExactStart(SteppedSlave):
            variables = (Var.parameter("k", 0.1 + 0.2, "N m s/rad", "a start %.16g loses"),
                         Var.input("u", 1 / 3, "", "dimensionless input"),
                         Var.output("y", 0.0, "kg/m3", "output"))
    """))
    fmu = build_fmu(script, tmp_path)
    md = read_model_description(str(fmu))
    v = {x.name: x for x in md.modelVariables}
    assert float(v["k"].start) == 0.1 + 0.2 and float(v["u"].start) == 1 / 3
    assert v["k"].unit == "N m s/rad" and v["u"].unit is None and v["y"].unit == "kg/m3"
    assert v["k"].variability == "fixed" and v["u"].variability == "continuous"
    root = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    base = root.find("UnitDefinitions/Unit[@name='N m s/rad']/BaseUnit").attrib
    assert base == {"kg": "1", "m": "2", "s": "-1", "rad": "-1"}
    assert [u.attrib for u in root.find("ModelStructure/Outputs")] == [{"index": "3", "dependencies": ""}]
    assert [u.attrib for u in root.find("ModelStructure/InitialUnknowns")] == [{"index": "3"}]
    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
    assert "resources/drillcosim/fmus/common/fmi.py" in names and "resources/exactstart_model.py" in names
    assert not any("__pycache__" in n for n in names)


@pytest.mark.parametrize("unit, expected", [
    ("N m s/rad", (1, 2, -1, 0, 0, 0, 0, -1)), ("kg m2", (1, 2, 0, 0, 0, 0, 0, 0)),
    ("kg/m3", (1, -3, 0, 0, 0, 0, 0, 0)), ("m/s2", (0, 1, -2, 0, 0, 0, 0, 0)),
    ("1/s", (0, 0, -1, 0, 0, 0, 0, 0)), ("Pa", (1, -1, -2, 0, 0, 0, 0, 0)),
])
def test_unit_exponents(unit, expected):
    assert unit_exponents(unit) == expected


def test_unknown_unit_is_a_build_error():
    with pytest.raises(BuildError, match="unknown symbol 'furlong'"):
        unit_exponents("furlong/s")


def test_build_all_names_missing_slave_scripts(tmp_path):
    with pytest.raises(BuildError, match="no slave script for \\['nonexistent'\\]"):
        build_all(tmp_path, components=("nonexistent",))


def _reference_mass(x0, v0, F, m, c, h, n_sub, n):
    """The toy mass's scheme in a plain loop; ``h`` a step size or one per step."""
    state, out = np.array([x0, v0]), []
    for dt in np.broadcast_to(h, (n,)):
        mass_substeps(state, F, m, c, dt, n_sub)
        out.append(state.copy())
    return np.array(out)


class _Mass:
    """A ToyMass instance driven with fmpy's FMU2Slave."""

    def __init__(self, fmu, unzip_dir, name):
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip_dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()

    def run(self, params, n_sub, F, h, n):
        f, vr = self.fmu, self.vr
        f.setupExperiment(startTime=0.0)
        f.setReal([vr[k] for k in params], list(params.values()))
        f.setInteger([vr["n_sub"]], [n_sub])
        f.enterInitializationMode()
        f.exitInitializationMode()
        f.setReal([vr["F"]], [F])
        out = []
        for k in range(n):
            f.doStep(k * h, h)
            out.append(f.getReal([vr["x"], vr["v"]]))
        return np.array(out)


def test_two_instances_in_one_process_and_reset(toy_fmus):
    init_numba_in_host()
    unzip = extract(str(toy_fmus["toy_mass"]))
    a, b = _Mass(toy_fmus["toy_mass"], unzip, "a"), _Mass(toy_fmus["toy_mass"], unzip, "b")
    pa, pb = dict(m=1.0, c=0.1, x0=0.2, v0=0.0), dict(m=3.0, c=0.9, x0=-0.1, v0=0.5)
    ra = a.run(pa, 2, 0.3, 0.05, 40)
    rb = b.run(pb, 5, -1.0, 0.05, 40)
    # each instance equals its own reference: no state shared between them
    np.testing.assert_array_equal(ra, _reference_mass(0.2, 0.0, 0.3, 1.0, 0.1, 0.05, 2, 40))
    np.testing.assert_array_equal(rb, _reference_mass(-0.1, 0.5, -1.0, 3.0, 0.9, 0.05, 5, 40))
    a.fmu.reset()
    np.testing.assert_array_equal(a.run(pa, 2, 0.3, 0.05, 40), ra)   # reset, rerun: identical
    for m in (a, b):
        m.fmu.terminate()
        m.fmu.freeInstance()


_OUTSIDE = """
import importlib.util, json, sys
# no project code from the repository: drop the editable-install finder and repo paths
sys.meta_path[:] = [f for f in sys.meta_path
                    if not getattr(f, "__module__", "").startswith("__editable__")]
sys.path[:] = [p for p in sys.path if not p.startswith(REPO)]
assert importlib.util.find_spec("drillcosim") is None
import numba, numpy
numba.njit(lambda x: x[0] + 1.0)(numpy.zeros(1))   # JIT set up by the host (drillcosim.cosim.master)
from fmpy import simulate_fmu
res = simulate_fmu(sys.argv[1], stop_time=1.0, output_interval=0.1, output=["x", "v"],
                   start_values={"m": 1.5, "F": 0.4, "n_sub": 3})
print(json.dumps(dict(x=res["x"].tolist(), v=res["v"].tolist(), time=res["time"].tolist(),
                      fmus=sys.modules["drillcosim.fmus"].__file__, numba=sys.modules["numba"].__file__)))
"""


def test_runs_from_a_copy_outside_the_repo(toy_fmus, tmp_path):
    copy = tmp_path / "elsewhere" / "ToyMass.fmu"
    copy.parent.mkdir()
    copy.write_bytes(toy_fmus["toy_mass"].read_bytes())
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-I", "-c", _OUTSIDE.replace("REPO", repr(str(REPO))),
                           str(copy)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert not out["fmus"].startswith(str(REPO))   # the package carried in the FMU's resources
    assert "site-packages" in out["numba"]          # numba from the installed environment
    # simulate_fmu steps by differences of its output grid (0.1 give or take an ulp)
    ref = _reference_mass(0.1, 0.0, 0.4, 1.5, 0.5, np.diff(out["time"]), 3, 10)
    np.testing.assert_array_equal(out["x"], [0.1, *ref[:, 0]])
    np.testing.assert_array_equal(out["v"], [0.0, *ref[:, 1]])

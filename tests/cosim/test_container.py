"""DrillString.fmu, the chapter-5 drill string as one FMU (fmpy's container FMU).

The container steps every component with the values of the last communication point and
then transfers the connections: the master's Jacobi scheme, at the same t_k = t_0 + k h,
from the same start values (written with repr, which round-trips) and the same initial
coupling values (the components' outputs in initialization mode).  Its results must
therefore equal the master's Jacobi run of the same file bit for bit.
"""
import json
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from drillcosim.app.cli import main
from drillcosim.cosim.container import DEFAULT_SYSTEM_FILE, OUTPUTS, build_drillstring
from drillcosim.cosim.master import init_numba_in_host, simulate
from drillcosim.cosim.system import SystemFileError, load_system, parse_system
from drillcosim.presets import chapter2, chapter5
from drillcosim.systems import lumped
from drillcosim.systems.chapter5 import system_description, write_system_file

SYSTEM = chapter5(model="AST")
T_END = 2.0 * SYSTEM.pipe.L / SYSTEM.pipe.c_t
"""Chosen: a change of the rig's rotary speed reaches the bit after one torsional transit
L / c_t (0.31 s at L = 1000 m); two let the bit respond."""
REFS = {var: f"{comp}.{var}" for comp, var in OUTPUTS}


def _data(fmu_dir, macro_step=None, **changes) -> dict:
    """The Jacobi system description of SYSTEM over T_END, recording every container
    output; ``changes`` are parameter values by "component.parameter"."""
    h = SYSTEM.pipe.dt if macro_step is None else macro_step
    data = system_description(SYSTEM, fmu_dir, round(T_END / h) * h, macro_step=h,
                              algorithm="jacobi", outputs=list(REFS.values()))
    for ref, value in changes.items():
        comp, name = ref.split(".", 1)
        data["components"][comp]["parameters"][name] = value
    return data


@pytest.fixture(scope="module")
def packed(drill_fmus, tmp_path_factory):
    """{macro step: (system file, DrillString.fmu)} at h = dt and h = 2 dt (the components
    sub-step inside a step)."""
    init_numba_in_host()
    out = {}
    for h in (SYSTEM.pipe.dt, 2.0 * SYSTEM.pipe.dt):
        folder = tmp_path_factory.mktemp("drillstring")
        path = write_system_file(_data(drill_fmus, h), folder / "jacobi.toml")
        out[h] = path, build_drillstring(path, folder)
    return out


def _container_run(fmu, system, **options):
    return simulate_fmu(str(fmu), output_interval=system.macro_step,
                        stop_time=system.stop_time, output=list(REFS), **options)


def _assert_same(theirs, ours):
    """The container's record equals the master's, bit for bit, output by output."""
    assert ours.ok, ours.message
    np.testing.assert_array_equal(theirs["time"], ours.time)
    for var, ref in REFS.items():
        np.testing.assert_array_equal(theirs[var], ours.values[ref], err_msg=var)


def test_drillstring_validates_and_steps_its_components_on_one_thread(packed):
    for _, fmu in packed.values():
        assert validate_fmu(str(fmu)) == []
        with zipfile.ZipFile(fmu) as z:
            config = json.loads(z.read("resources/container.json"))
        assert config["parallelDoStep"] is False   # fmpy 0.3.32's binary aborts the host with it


@pytest.mark.parametrize("step", ["dt", "2 dt"])
def test_drillstring_is_the_masters_jacobi_run_bit_for_bit(packed, step):
    path, fmu = list(packed.values())[step == "2 dt"]
    system = load_system(path)
    _assert_same(_container_run(fmu, system), simulate(system))


def test_file_values_are_the_container_start_values(packed):
    path, fmu = packed[SYSTEM.pipe.dt]
    system = load_system(path)
    md = read_model_description(str(fmu))
    starts = {v.name: v.start for v in md.modelVariables}
    pipe = system.component("pipe").parameters
    assert float(starts["H_0"]) == pipe["H_0"] and float(starts["Omega_0"]) == pipe["Omega_0"]
    for comp in system.components:
        for name, value in comp.parameters.items():
            if name not in ("H_0", "Omega_0"):
                assert type(value)(starts[f"{comp.name}.{name}"]) == value, (comp.name, name)
    assert md.defaultExperiment.stepSize == repr(system.macro_step)


def test_inputs_and_parameters_set_by_a_host_reach_the_components(packed, drill_fmus):
    """Omega_0 and a BHA parameter as start values, H_0 as an input signal set before every
    step: the master's run with those values in the file, and not the nominal run."""
    path, fmu = packed[SYSTEM.pipe.dt]
    system = load_system(path)
    changes = {"pipe.Omega_0": 1.1 * SYSTEM.rig.Omega_0, "pipe.H_0": 0.9 * SYSTEM.rig.H_0,
               "bha.V_init": 2.0 * system.component("bha").parameters["V_init"]}
    # one row: held as it is (fmpy's interpolation between two equal rows rounds)
    signal = np.array([(0.0, changes["pipe.H_0"])], dtype=[("time", "f8"), ("H_0", "f8")])
    theirs = _container_run(fmu, system, input=signal, start_values={
        "Omega_0": changes["pipe.Omega_0"], "bha.V_init": changes["bha.V_init"]})
    _assert_same(theirs, simulate(parse_system(_data(drill_fmus, **changes))))
    nominal = simulate(system)
    for var in ("Omega_b", "V_b", "T_0", "V_0"):
        assert theirs[var][-1] != nominal.values[REFS[var]][-1], var


def test_only_the_jacobi_chapter5_composition_is_packed(drill_fmus, tmp_path):
    data = _data(drill_fmus)
    data["algorithm"] = "gauss-seidel"
    with pytest.raises(SystemFileError, match="algorithm = 'gauss-seidel'.*Jacobi"):
        build_drillstring(parse_system(data), tmp_path)
    data = lumped.system_description(chapter2(model="AST"), drill_fmus, 0.1)
    data["algorithm"] = "jacobi"
    with pytest.raises(SystemFileError, match="packs the chapter-5 drill string"):
        build_drillstring(parse_system(data), tmp_path)
    assert not (tmp_path / "DrillString.fmu").exists()


def test_cli_packs_the_nominal_ast_point_by_default(tmp_path, capsys):
    out = tmp_path / "fmus"
    assert main(["fmus", "build", "--out", str(out), "--drillstring"]) == 0
    assert str(out / "DrillString.fmu") in capsys.readouterr().out
    system = load_system(out / DEFAULT_SYSTEM_FILE)
    assert system.algorithm == "jacobi" and system.component("bha").parameters["model"] == "AST"
    assert {c.fmu for c in system.components} == {out.resolve() / f for f in
                                                   ("DrillPipe.fmu", "BitRock.fmu", "BhaAst.fmu")}
    md = read_model_description(str(out / "DrillString.fmu"))
    assert md.defaultExperiment.stopTime == repr(system.stop_time)
    gauss_seidel = write_system_file(system_description(SYSTEM, out, 0.01), tmp_path / "gs.toml")
    assert main(["fmus", "build", "--out", str(out), "--drillstring", str(gauss_seidel)]) == 2
    assert capsys.readouterr().err.startswith("error: ")

"""Parameters checked when the system file is loaded: the error names the system file,
the component, the key, the value and the allowed range (before any FMU is instantiated)."""
import pytest

from cosim_systems import toml
from drillcosim.cosim.system import SystemFileError, load_system
from drillcosim.presets import chapter5
from drillcosim.systems.chapter5 import system_description


@pytest.mark.parametrize("component, change, expected", [
    ("pipe", {"L": -1.0}, "components.pipe.parameters.L = -1.0: DrillPipeParams.L = -1.0 is "
                          "outside the allowed range (0, 15000] (chosen: the deepest boreholes"),
    ("bitrock", {"n_theta": 1}, "components.bitrock.parameters.n_theta = 1: BitRockParams.n_theta "
                                "= 1 is outside the allowed range [2, 1e+06]"),
    ("pipe", {"r_pi": 0.07}, "components.pipe.parameters.r_pi = 0.07: DrillPipeParams.r_pi = 0.07 "
                             "is outside the allowed range [0, 0.067)"),
    ("bha", {"model": "ASTX"}, "components.bha.parameters.model = 'ASTX': BHAParams.model = "
                               "'ASTX' is not allowed; choose one of ['AST', 'BM']"),
    ("pipe", {"L": 1.0}, "components.pipe.parameters: axial Courant number C = c dt / dx"),
])
def test_bad_parameters_are_refused_at_load(drill_fmus, tmp_path, component, change, expected):
    data = system_description(chapter5(model="AST"), drill_fmus, 0.01)
    data["components"][component]["parameters"].update(change)
    path = tmp_path / "bad.toml"
    path.write_text(toml(data))
    with pytest.raises(SystemFileError) as err:
        load_system(path)
    message = str(err.value)
    assert message.startswith(f"{path}: {expected}")
    if change == {"L": 1.0}:
        assert "= 5.0 is outside the allowed range (0, 1]" in message   # c_a dt / L = 5
    assert "\n" not in message and "unknown error" not in message


def test_bound_of_the_model_description_is_checked(toy_fmus, tmp_path):
    """min / max attributes, as any FMU may declare them (here written into a copy of the
    toy mass's model description)."""
    import zipfile
    src, fmu = toy_fmus["toy_mass"], tmp_path / "Bounded.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(fmu, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'<Real start="2.0"', b'<Real min="0.5" max="10.0" start="2.0"', 1)
                assert b'min="0.5"' in data
            zout.writestr(item, data)
    from cosim_systems import oscillator
    data = oscillator({**toy_fmus, "toy_mass": fmu})
    data["components"]["mass"]["parameters"] = {"m": 20.0}
    path = tmp_path / "s.toml"
    path.write_text(toml(data))
    with pytest.raises(SystemFileError, match=r"components.mass.parameters.m = 20.0 is outside "
                                              r"the allowed range \[0.5, 10.0\]"):
        load_system(path)

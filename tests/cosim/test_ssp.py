"""SSP 1.0 packages of system files (drillcosim.cosim.ssp): valid against the SSP schema,
read back as the same System, run by the master bit for bit as the system file, and by
libcosim and fmpy bit for bit as the master's Jacobi (no component here computes with the
communication step size or time, so their ulp-level differences in both cannot reach
the results: the module doc); a bad package is one error naming the package, the element
and what is allowed."""
import dataclasses
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.ssp.ssd import find_components, read_ssd, validate_tree
from lxml import etree

from cosim_systems import toml
from drillcosim.app.cli import main
from drillcosim.cosim.build import build_fmu
from drillcosim.cosim.master import simulate
from drillcosim.cosim.records import read_results
from drillcosim.cosim.ssp import (NS, SSD, SspError, export_ssp, open_ssp, simulate_ssp_fmpy,
                                  simulate_ssp_libcosim)
from drillcosim.cosim.system import load_system
from drillcosim.presets import chapter5
from drillcosim.systems.chapter5 import system_description, write_system_file

LABEL = 'say "a" & <b>\n\ttab'   # XML's special characters, a line break and a tab


@pytest.fixture(scope="module")
def files(drill_fmus, tmp_path_factory):
    """System files and their packages (written by `drillcosim ssp export`): the chapter-5
    AST string for 50 PDE steps, Gauss-Seidel and Jacobi, and both with TopDrive and
    Drawworks ahead of the pipe (rig, rig_jacobi), and two toy gains in a loop
    (Jacobi, 20 steps) with parameters of every FMI type."""
    out = tmp_path_factory.mktemp("ssp")
    gain = build_fmu(Path(__file__).with_name("toy_gain.py"), out / "fmus")
    s = chapter5(model="AST")
    paths = {alg: write_system_file(system_description(s, drill_fmus, 0.05, algorithm=alg),
                                    out / f"ch5_{alg}.toml") for alg in ("gauss-seidel", "jacobi")}
    for key, alg in (("rig", "gauss-seidel"), ("rig_jacobi", "jacobi")):
        paths[key] = write_system_file(
            system_description(s, drill_fmus, 0.05, algorithm=alg,
                               topdrive={"controller": "ztorque"}, drawworks={"mode": "rop"}),
            out / f"ch5_{key}.toml")
    gains = dict(
        stop_time=1.0, macro_step=0.05, algorithm="jacobi", order=["g2", "g1"],
        outputs=["g1.y", "g2.y", "g1.n_label", "g2.n_label"], limits={"g1.y": [-10.0, 10.0]},
        connections=[["g1.y", "g2.u"], ["g2.y", "g1.u"]],
        components={"g1": {"fmu": str(gain), "parameters": dict(
                        gain=0.1 + 0.2, repeat=2, negate=True, offset=1 / 3, label=LABEL)},
                    "g2": {"fmu": str(gain), "parameters": dict(
                        gain=0.5, repeat=1, negate=False, offset=-0.0, label="plain")}})
    (out / "gains.toml").write_text(toml(gains))
    paths["gains"] = out / "gains.toml"
    packages = {}
    for key, path in paths.items():
        packages[key] = out / f"{path.stem}.ssp"
        assert main(["ssp", "export", str(path), str(packages[key])]) == 0
    return paths, packages


def _same(value):
    """A value by type and repr: -0.0 and 0.0, 1 and 1.0, True and 1 differ."""
    return type(value), repr(value)


def test_packages_are_valid_ssp_with_inline_parameter_sets(files):
    paths, packages = files
    for key, package in packages.items():
        system = load_system(paths[key])
        ssd = read_ssd(str(package), validate=True)   # fmpy: the SSD schema
        assert [(c.name, c.source) for c in find_components(ssd.system)] == [
            (c.name, f"resources/{c.fmu.name}") for c in system.components]
        with zipfile.ZipFile(package) as z:
            root = etree.fromstring(z.read(SSD))
            assert sorted(z.namelist()) == sorted({SSD, *(f"resources/{c.fmu.name}"
                                                         for c in system.components)})
        for pset in root.iterfind(".//ssv:ParameterSet", NS):
            # the SSD schema admits any content in ParameterValues: check the set itself
            validate_tree(etree.fromstring(etree.tostring(pset)), "SystemStructureParameterValues.xsd")
        read = {c.name: {p.name: p.value for b in c.parameterBindings for s in b.parameterValues
                         for p in s.parameters} for c in find_components(ssd.system)}
        assert read == {c.name: {k: _text(v) for k, v in c.parameters.items()}
                        for c in system.components}


def _text(value) -> str:
    """The SSV text of a value, as SSV defines it (xs:double, xs:int, xs:boolean, text)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def test_reading_a_package_gives_the_system_of_the_file(files):
    paths, packages = files
    for key, path in paths.items():
        ours = load_system(path)
        with open_ssp(packages[key]) as back:
            assert back.source == str(packages[key])
            for f in dataclasses.fields(ours):
                if f.name not in ("components", "source"):
                    assert getattr(back, f.name) == getattr(ours, f.name), f.name
            for mine, theirs in zip(ours.components, back.components, strict=True):
                assert (theirs.name, theirs.model) == (mine.name, mine.model)
                assert theirs.fmu.read_bytes() == mine.fmu.read_bytes()
                assert ({k: _same(v) for k, v in theirs.parameters.items()}
                        == {k: _same(v) for k, v in mine.parameters.items()})


@pytest.mark.parametrize("system", ["gauss-seidel", "rig"])
def test_the_master_runs_the_package_as_the_system_file(files, tmp_path, system):
    paths, packages = files
    runs = {}
    for key, path in (("file", paths[system]), ("package", packages[system])):
        assert main(["run", str(path), "--out", str(tmp_path / key), "--quiet", "--no-plots"]) == 0
        runs[key] = read_results(tmp_path / key)
    assert runs["package"].rows == runs["file"].rows == 51
    np.testing.assert_array_equal(runs["package"].time, runs["file"].time)
    assert runs["package"].values.keys() == runs["file"].values.keys()
    for name, column in runs["file"].values.items():
        np.testing.assert_array_equal(runs["package"].values[name], column, err_msg=name)


@pytest.mark.parametrize("key", ["jacobi", "rig_jacobi", "gains"])
def test_libcosim_and_fmpy_run_the_package_as_the_masters_jacobi(files, key):
    paths, packages = files
    ours = simulate(load_system(paths[key]))
    assert ours.ok, ours.message
    for theirs in (simulate_ssp_libcosim(packages[key]), simulate_ssp_fmpy(packages[key])):
        assert theirs.ok, theirs.message
        np.testing.assert_array_equal(theirs.time, ours.time[1:])   # both record t_1 .. t_N
        assert theirs.values.keys() == ours.values.keys()
        for name, column in ours.values.items():
            np.testing.assert_array_equal(theirs.values[name], column[1:], err_msg=name)
    if key == "gains":   # the Integer output carries the String parameter's length
        assert set(ours.values["g1.n_label"]) == {len(LABEL)}


def test_fmpy_and_libcosim_refuse_gauss_seidel(files):
    package = files[1]["gauss-seidel"]
    with pytest.raises(ValueError, match="fmpy's SSP simulator is Jacobi"):
        simulate_ssp_fmpy(package)
    with pytest.raises(ValueError, match="libcosim's fixed-step algorithm is Jacobi"):
        simulate_ssp_libcosim(package)


def test_text_xml_cannot_hold_is_refused_on_export(files, tmp_path):
    paths, _ = files
    system = load_system(paths["gains"])
    g1 = dataclasses.replace(system.components[0], parameters={"label": "bell \x07"})
    with pytest.raises(SspError, match=r"components.g1.parameters.label = 'bell \\x07': XML 1.0"):
        export_ssp(dataclasses.replace(system, components=(g1, *system.components[1:])),
                   tmp_path / "bell.ssp")
    assert list(tmp_path.iterdir()) == []   # neither the package nor a partial file


def _rewrite(package: Path, out: Path, old: str, new: str) -> Path:
    """A copy of ``package`` with ``old`` replaced by ``new`` once in its SSD."""
    with zipfile.ZipFile(package) as src, zipfile.ZipFile(out, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == SSD:
                assert data.decode().count(old) >= 1, old
                data = data.decode().replace(old, new, 1).encode()
            dst.writestr(name, data)
    return out


BAD = {   # name: (old, new), the fragments of the error
    "unknown connector": (('<ssd:Connector name="n_label" kind="output">',
                           '<ssd:Connector name="n_labels" kind="output">'),
                          ["Component 'g1'", "Connector 'n_labels'",
                           "resources/ToyGain.fmu has no variable 'n_labels'", "it has ["]),
    "invalid kind": (('kind="output"', 'kind="sideways"'),
                     ["not valid SSP 1.0", "'kind'", "sideways", "input", "parameter"]),
    "wrong causality": (('name="u" kind="input"', 'name="u" kind="output"'),
                        ["Connector 'u' is output", "the FMU's variable is input Real"]),
    "parameter type": (('<ssv:Integer value="2"/>', '<ssv:Real value="2.0"/>'),
                       ["Parameter 'repeat' is given as Real", "the FMU's variable is Integer"]),
    "no run annotation": (('type="org.drillcosim.run"', 'type="org.example.other"'),
                          ["'org.drillcosim.run'", "SSP 1.0 has no macro step"]),
    "system connectors": (('<ssd:Elements>', '<ssd:Connectors><ssd:Connector name="x" '
                           'kind="input"/></ssd:Connectors><ssd:Elements>'),
                          ["<Connectors>", "are not supported", "allowed: FMU components"]),
    "unknown connection end": (('endConnector="u"', 'endConnector="v"'),
                               ["Connection 0", "has no Connector 'v'", "allowed: the connectors it declares"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_package_is_one_error_naming_the_element(files, tmp_path, capsys, case):
    (old, new), fragments = BAD[case]
    bad = _rewrite(files[1]["gains"], tmp_path / "bad.ssp", old, new)
    _refused(bad, capsys, tmp_path, [str(bad), SSD, *fragments])


def test_not_a_package_is_one_error(files, tmp_path, capsys):
    text = tmp_path / "text.ssp"
    text.write_text("not a zip")
    _refused(text, capsys, tmp_path, [str(text), "not a readable SSP package (a zip file)"])
    empty = tmp_path / "empty.ssp"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("resources/ToyGain.fmu", b"")
    _refused(empty, capsys, tmp_path, [str(empty), "SystemStructure.ssd is missing",
                                       "resources/ToyGain.fmu"])
    with pytest.raises(SspError, match="SystemStructure.ssd is missing"):
        with open_ssp(empty):
            pass


def _refused(package: Path, capsys, tmp_path: Path, fragments) -> None:
    """`drillcosim run` refuses the package: exit 2, one line naming ``fragments``, no
    traceback, no output folder."""
    out = tmp_path / "out"
    assert main(["run", str(package), "--out", str(out), "--quiet"]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("error: ") and captured.err.count("\n") == 1, captured.err
    assert "Traceback" not in captured.err + captured.out
    for text in fragments:
        assert text in captured.err, (text, captured.err)
    assert not out.exists()

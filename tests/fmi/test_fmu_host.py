"""The FMUs in a host Python of their own: isolation between FMUs and builds, requirements.

Each probe runs in a fresh interpreter in which drillcosim and pythonfmu cannot be
imported (``sys.modules[name] = None``, what a host without them sees), from a folder
outside the repository, through fmpy as an external master drives the FMUs.
"""
import json
import re
import shutil
import subprocess
import sys
import textwrap
import tomllib
import zipfile
from pathlib import Path

import pytest

from drillcosim.cosim import build
from drillcosim.fmus.common import host

ROOT = Path(__file__).parents[2]
BLOCK = ("import sys\nfor _name in ('drillcosim', 'pythonfmu'):\n    sys.modules[_name] = None\n"
         # what the README asks of a Python host: numba's JIT set up outside any FMU call
         "import numba, numpy\nnumba.njit(lambda x: x[0] + 1.0)(numpy.zeros(1))\n")


def probe(code: str, args, cwd: Path, blocked=()) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh isolated interpreter (no drillcosim, no pythonfmu, and the
    ``blocked`` packages made unimportable) with ``args``; returns the finished process."""
    extra = "".join(f"sys.modules[{name!r}] = None\n" for name in blocked)
    return subprocess.run([sys.executable, "-I", "-c", BLOCK + extra + textwrap.dedent(code),
                           *map(str, args)], cwd=cwd, capture_output=True, text=True,
                          timeout=600)


def test_minimum_versions_are_pyproject_dependencies():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    pins = dict(d.split(">=")[0:2] for d in meta["dependencies"] if ">=" in d)
    assert {n: pins[n].split(",")[0] for n in build.MINIMUM_VERSIONS} == build.MINIMUM_VERSIONS
    assert meta["requires-python"] == f">={build.PYTHON_MINIMUM}"


def test_requirements_follow_each_components_imports():
    package = build.FMUS_PACKAGE
    assert build.third_party_imports(package / "bitrock" / "slave.py") == {"numpy", "numba", "scipy"}
    for script in ("drillpipe/slave.py", "bha_ast/slave.py", "drillpipe/lumped_slave.py",
                   "bha_ast/lumped_slave.py"):
        assert build.third_party_imports(package / script) == {"numpy", "numba"}, script


def test_an_unlisted_import_fails_the_build(tmp_path):
    script = tmp_path / "needs_pandas.py"
    script.write_text("import pandas\nfrom drillcosim.fmus.common.fmi import SteppedSlave\n"
                      "class NeedsPandas(SteppedSlave):\n    variables = ()\n")
    with pytest.raises(build.BuildError, match=r"imports \['pandas'\].*MINIMUM_VERSIONS"):
        build.requirements(script)


def test_host_check_names_each_unmet_requirement(monkeypatch):
    python, packages = host.read_requirements("# python>=3.11\nnumpy>=1.26\nnot_a_package>=2.0\n"
                                              "numba>=999.1\n")
    assert python == "3.11" and packages == [("numpy", "1.26"), ("not_a_package", "2.0"),
                                             ("numba", "999.1")]
    problems = host.missing("99.0", packages)
    assert problems[0].startswith("python>=99.0 (running: ")
    assert problems[1:] == ["not_a_package>=2.0 (not installed)",
                            f"numba>=999.1 (installed: {__import__('numba').__version__})"]
    assert host.missing(python, packages[:1]) == []
    assert host.version_tuple("2.1.0rc1") == (2, 1, 0) and host.version_tuple("dev") == ()


def test_each_fmu_carries_its_requirements_and_a_private_package(project_fmus):
    names = set()
    for model, (path, _) in project_fmus.items():
        with zipfile.ZipFile(path) as z:
            manifest = json.loads(z.read("resources/drillcosim_fmu.json"))
            required = z.read("resources/requirements.txt").decode().split()
            entry = z.read("resources/slavemodule.txt").decode().strip()
            listed = z.namelist()
        package = manifest["package"]
        assert manifest["class"] == model and entry == f"{package}_fmu"
        assert f"resources/{package}/common/fmi.py" in listed
        assert f"resources/{package}/_pythonfmu/fmi2slave.py" in listed
        assert not any(n.startswith("resources/drillcosim/") for n in listed)
        assert required[:2] == ["#", f"python>={build.PYTHON_MINIMUM}"]
        assert required[2:] == manifest["requires"]
        names.add(package)
    assert len(names) == len(project_fmus)


RUN_ALL = """
    import shutil, sys
    from fmpy import extract, read_model_description, simulate_fmu
    from fmpy.fmi2 import FMU2Slave

    paths = sys.argv[1:]
    for path in paths + paths[::-1]:   # fmpy deletes each extraction folder after the run
        result = simulate_fmu(path, stop_time=0.02, output_interval=2e-3)   # 2 ms: every dt divides it
        assert len(result) == 11, (path, len(result))

    def instance(path, name):
        folder = extract(path)
        md = read_model_description(path)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, instanceName=name,
                        modelIdentifier=md.coSimulation.modelIdentifier)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        return fmu, folder

    # all five at once, interleaved, each extraction folder deleted once instantiated, and
    # a second instance of each from a new folder after the first folder is gone
    first = [instance(p, f"a{i}") for i, p in enumerate(paths)]
    for _, folder in first:
        shutil.rmtree(folder, ignore_errors=True)
    second = [instance(p, f"b{i}") for i, p in enumerate(paths)]
    t = 0.0
    for _ in range(5):
        for fmu, _ in first + second:
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=2e-3)
        t += 2e-3
    carried = sorted(n for n in sys.modules if n.startswith("drillcosim_") and n.count(".") == 0
                     and not n.endswith(("_fmu", "_host")))
    print(len(carried), "packages")
    assert not any(n == "drillcosim" or n.startswith("drillcosim.") for n in sys.modules
                   if sys.modules[n] is not None)
    for fmu, _ in first + second:
        fmu.terminate()
        fmu.freeInstance()
"""


def test_all_fmus_load_in_any_order_without_drillcosim(project_fmus, tmp_path):
    paths = [path for path, _ in project_fmus.values()]
    done = probe(RUN_ALL, paths, tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert f"{len(paths)} packages" in done.stdout


SIDE_BY_SIDE = """
    import sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    def run(paths, steps=20):
        fmus = []
        for i, path in enumerate(paths):
            md = read_model_description(path)
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), instanceName=f"p{i}",
                            modelIdentifier=md.coSimulation.modelIdentifier)
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.setReal([v.valueReference for v in md.modelVariables if v.name == "H_0"], [1e5])
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            vr = [v.valueReference for v in md.modelVariables if v.name == "V_0"]
            fmus.append((fmu, vr))
        rows = []
        for k in range(steps):
            for fmu, vr in fmus:
                fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
            rows.append([fmu.getReal(vr)[0] for fmu, vr in fmus])
        return rows

    a, b = sys.argv[1:3]
    together = run([a, b])
    print("DIFFER" if together[-1][0] != together[-1][1] else "SAME")
    assert [r[0] for r in together] == [r[0] for r in run([a])]
    assert [r[1] for r in together] == [r[0] for r in run([b])]
"""


def test_two_builds_of_different_versions_run_side_by_side(project_fmus, tmp_path, monkeypatch):
    """A DrillPipe built from a changed copy of the components (another k_a default) runs
    in one process with today's: each gives its own results, so neither imported the
    other's modules."""
    copy = tmp_path / "fmus"
    shutil.copytree(build.FMUS_PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    params = copy / "drillpipe" / "params.py"
    text = params.read_text()
    assert text.count('k_a: float = param(0.5, "1/s"') == 1
    params.write_text(text.replace('k_a: float = param(0.5, "1/s"', 'k_a: float = param(5.0, "1/s"'))
    monkeypatch.setattr(build, "FMUS_PACKAGE", copy)
    other = build.build_fmu(copy / "drillpipe" / "slave.py", tmp_path / "other")
    ours = project_fmus["DrillPipe"][0]
    names = [json.loads(zipfile.ZipFile(p).read("resources/drillcosim_fmu.json"))["package"]
             for p in (ours, other)]
    assert names[0] != names[1]
    done = probe(SIDE_BY_SIDE, [ours, other], tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "DIFFER" in done.stdout


MISSING = """
    import sys
    from fmpy import simulate_fmu
    messages = []
    def logger(env, name, status, category, message):
        messages.append(message.decode())
    try:
        simulate_fmu(sys.argv[1], stop_time=0.01, output_interval=1e-3, logger=logger)
    except Exception as err:
        print("FAILED:", type(err).__name__, err)
    hits = [m for m in messages if "cannot run in this Python" in m]
    print(len(hits), "message(s)")
    print(hits[0] if hits else messages)
"""


def test_a_missing_host_package_fails_instantiation_with_one_message(project_fmus, tmp_path):
    done = probe(MISSING, [project_fmus["BitRock"][0]], tmp_path, blocked=("scipy",))
    assert done.returncode == 0, done.stderr[-3000:]
    assert "FAILED:" in done.stdout and "1 message(s)" in done.stdout, done.stdout
    assert "BitRock.fmu cannot run" in done.stdout
    assert "scipy>=1.11 (not installed)" in done.stdout and "pip install 'scipy>=1.11'" in done.stdout
    # the pipe does not need scipy: it runs in the same host
    ok = probe(MISSING, [project_fmus["DrillPipe"][0]], tmp_path, blocked=("scipy",))
    assert "FAILED" not in ok.stdout and "0 message(s)" in ok.stdout, ok.stdout + ok.stderr[-2000:]


def test_only_the_fmi_plumbing_imports_pythonfmu():
    """The components reach pythonfmu through fmus/common/fmi.py, which prefers the
    runtime an FMU carries; a direct import would need pythonfmu in the host."""
    direct = [str(p.relative_to(build.FMUS_PACKAGE)) for p in build.FMUS_PACKAGE.rglob("*.py")
              if p.name != "fmi.py" and re.search(r"^\s*(from|import) pythonfmu", p.read_text(), re.M)]
    assert direct == []

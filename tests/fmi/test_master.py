"""The co-simulation master on toy FMUs: Gauss-Seidel and Jacobi against hand-written
loops of the same schemes, the exact macro grid, convergence to the exact oscillator,
failing components, system-file validation, results on disk."""
import copy
import math

import numpy as np
import pytest

from toy_mass import mass_substeps as _mass_kernel
from toys import build_toys
from drillcosim.cosim.master import format_timing, simulate
from drillcosim.cosim.records import read_results, write_results
from drillcosim.cosim.system import SystemFileError, load_system, parse_system

M, C, K, X0, V0 = 2.0, 0.5, 8.0, 0.1, 0.0   # toy defaults (tests/fmi/toy_mass.py, toy_spring.py)
# The pure-Python twin of the FMU's njit kernel (numba emits no fused multiply-adds
# without fastmath, so both round alike).  Only the twin is used here: numba's cache of
# tests/fmi/toy_mass.py belongs to the module name "toy_mass" of the tests in tests/fmi.
mass_substeps = _mass_kernel.py_func


@pytest.fixture(scope="session")
def toy_fmus(tmp_path_factory):
    return build_toys(tmp_path_factory.mktemp("master_toys"))


def oscillator(fmus, **top):
    """Mass-spring oscillator split into two FMUs."""
    data = dict(stop_time=1.0, macro_step=0.05,
                components={"mass": {"fmu": str(fmus["toy_mass"]), "parameters": {"n_sub": 3}},
                            "spring": {"fmu": str(fmus["toy_spring"])}},
                connections=[["mass.v", "spring.v"], ["spring.F", "mass.F"]])
    data.update(top)
    return data


def reference(algorithm, order, h, n, n_sub=3):
    """The co-simulation scheme as one plain loop: rows [x, v, F, e] at t_0 .. t_n."""
    state, e = np.array([X0, V0]), X0
    F = -K * e
    rows = [[state[0], state[1], F, e]]
    for _ in range(n):
        if algorithm == "jacobi":
            v_old = state[1]
            mass_substeps(state, F, M, C, h, n_sub)
            e += h * v_old
        elif order == ("mass", "spring"):
            mass_substeps(state, F, M, C, h, n_sub)
            e += h * state[1]
        else:
            e += h * state[1]
            mass_substeps(state, -K * e, M, C, h, n_sub)
        F = -K * e
        rows.append([state[0], state[1], F, e])
    return np.array(rows)


@pytest.mark.parametrize("algorithm, order", [("gauss-seidel", ("mass", "spring")),
                                              ("gauss-seidel", ("spring", "mass")),
                                              ("jacobi", ("mass", "spring"))])
def test_master_equals_the_monolithic_loop_of_the_same_scheme(toy_fmus, algorithm, order):
    system = parse_system(oscillator(toy_fmus, algorithm=algorithm, order=list(order)))
    result = simulate(system)
    assert result.ok, result.message
    ref = reference(algorithm, order, 0.05, 20)
    got = np.column_stack([result.values[k] for k in ("mass.x", "mass.v", "spring.F", "spring.e")])
    np.testing.assert_array_equal(got, ref)   # same kernels, same operations: bit for bit


def test_record_is_on_the_exact_macro_grid(toy_fmus):
    data = oscillator(toy_fmus, start_time=0.3, stop_time=1.3, macro_step=0.1)
    data["components"]["fail"] = {"fmu": str(toy_fmus["toy_fail"]), "parameters": {"t_fail": 99.0}}
    result = simulate(parse_system(data))
    k = np.arange(11)
    np.testing.assert_array_equal(result.time, 0.3 + k * 0.1)
    # the FMUs were called with t_k = t0 + k h too: y = t_k + h after each step
    np.testing.assert_array_equal(result.values["fail.y"][1:], (0.3 + k[:-1] * 0.1) + 0.1)
    assert not np.array_equal(result.time, 0.3 + np.cumsum(np.r_[0.0, np.full(10, 0.1)]))


def exact_x(t):
    """x(t) of m x'' + c x' + k x = 0, x(0) = X0, x'(0) = V0 (underdamped)."""
    g = C / (2 * M)
    wd = math.sqrt(K / M - g * g)
    return np.exp(-g * t) * (X0 * np.cos(wd * t) + (V0 + g * X0) / wd * np.sin(wd * t))


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_coupling_error_is_first_order_in_the_macro_step(toy_fmus, algorithm):
    errors = []
    for h in (0.02, 0.01, 0.005):
        data = oscillator(toy_fmus, stop_time=2.0, macro_step=h, algorithm=algorithm,
                          outputs=["mass.x"])
        data["components"]["mass"]["parameters"]["n_sub"] = 1
        result = simulate(parse_system(data))
        errors.append(np.max(np.abs(result.values["mass.x"] - exact_x(result.time))))
    slopes = np.diff(np.log(errors)) / np.diff(np.log([0.02, 0.01, 0.005]))
    # explicit coupling with inputs held over h: order 1 (0.1 allows the pre-asymptotic drift)
    assert np.all(np.abs(slopes - 1.0) < 0.1), slopes


def test_two_instances_of_one_fmu_in_one_system(toy_fmus):
    data = oscillator(toy_fmus)
    data["components"]["mass2"] = {"fmu": str(toy_fmus["toy_mass"]), "parameters": {"n_sub": 3}}
    data["components"]["spring2"] = {"fmu": str(toy_fmus["toy_spring"]),
                                     "parameters": {"k": 2.0 * K}}
    data["connections"] += [["mass2.v", "spring2.v"], ["spring2.F", "mass2.F"]]
    result = simulate(parse_system(data))
    ref = reference("gauss-seidel", ("mass", "spring"), 0.05, 20)
    np.testing.assert_array_equal(result.values["mass.x"], ref[:, 0])
    assert not np.allclose(result.values["mass2.x"], ref[:, 0])   # its own, stiffer spring
    np.testing.assert_array_equal(result.values["spring2.F"], -2.0 * K * result.values["spring2.e"])


@pytest.mark.parametrize("mode, status, cause", [
    ("discard", "fmi2Discard", "toy limit reached (t_fail = 0.5 s)"),
    ("error", "fmi2Fatal", "RuntimeError: toy breakdown (t_fail = 0.5 s), 100% broken"),
])
def test_failing_component_stops_the_run_and_keeps_the_record(toy_fmus, tmp_path, mode, status, cause):
    data = oscillator(toy_fmus, macro_step=0.1)
    data["components"]["fail"] = {"fmu": str(toy_fmus["toy_fail"]),
                                  "parameters": {"t_fail": 0.5, "mode": mode}}
    data["connections"].append(["mass.x", "fail.u"])
    result = simulate(parse_system(data))
    assert result.status == "failed"
    assert result.message.startswith(f"component 'fail' failed in fmi2DoStep from t = 0.5 s "
                                     f"(macro step 5, h = 0.1 s) with {status}: ")
    assert f"fail: doStep from t = 0.5 s over dt = 0.1 s failed: {cause}" in result.message
    np.testing.assert_array_equal(result.time, np.arange(6) * 0.1)   # t_0 .. t_fail kept
    ref = reference("gauss-seidel", ("mass", "spring"), 0.1, 5)
    np.testing.assert_array_equal(result.values["mass.x"], ref[:, 0])
    # Gauss-Seidel: fail, after mass in the order, gets mass.x of the same macro step
    np.testing.assert_array_equal(result.values["fail.u_last"][1:], ref[1:, 0])
    back = read_results(write_results(result, tmp_path)["parquet"])
    assert back.status == "failed" and back.message == result.message
    np.testing.assert_array_equal(back.time, result.time)
    np.testing.assert_array_equal(back.values["mass.x"], result.values["mass.x"])


def test_failed_run_from_a_system_file_writes_its_partial_record(toy_fmus, tmp_path):
    system = tmp_path / "system.toml"
    system.write_text(f"""
stop_time = 1.0
macro_step = 0.1
connections = [["mass.v", "spring.v"], ["spring.F", "mass.F"]]
[components.mass]
fmu = "{toy_fmus['toy_mass'].as_posix()}"
[components.spring]
fmu = "{toy_fmus['toy_spring'].as_posix()}"
[components.fail]
fmu = "{toy_fmus['toy_fail'].as_posix()}"
parameters = {{ t_fail = 0.3 }}
""")
    result = simulate(system, progress=True)
    assert "component 'fail' failed in fmi2DoStep from t = 0.30000000000000004 s" in result.message
    write_results(result, tmp_path / "out")
    back = read_results(tmp_path / "out")
    assert back.status == "failed" and len(back.time) == 4
    assert back.metadata["system"]["source"] == str(system)
    assert back.metadata["system"]["components"]["fail"]["parameters"] == {"t_fail": 0.3}
    header = (tmp_path / "out" / "results.csv").read_text().splitlines()[0]
    assert header.split(",")[:3] == ['"time"', '"mass.x"', '"mass.v"']


def test_results_round_trip_exactly_through_parquet_and_csv(toy_fmus, tmp_path):
    import csv
    result = simulate(parse_system(oscillator(toy_fmus)))
    paths = write_results(result, tmp_path)
    back = read_results(tmp_path)
    assert back.status == "ok" and back.metadata == result.metadata and back.timing == result.timing
    with open(paths["csv"]) as f:
        rows = list(csv.DictReader(f))
    np.testing.assert_array_equal([float(r["time"]) for r in rows], result.time)
    for name, column in result.values.items():
        np.testing.assert_array_equal(back.values[name], column)
        np.testing.assert_array_equal([float(r[name]) for r in rows], column)


def test_timing_split_is_reported(toy_fmus):
    result = simulate(parse_system(oscillator(toy_fmus)))
    assert set(result.timing) == {"mass", "spring", "total"}
    assert all(v >= 0.0 for name in ("mass", "spring") for v in result.timing[name].values())
    assert "doStep" in format_timing(result.timing).splitlines()[0]


def _bad(fmus, change):
    data = copy.deepcopy(oscillator(fmus))
    change(data)
    return data


@pytest.mark.parametrize("change, match", [
    (lambda d: d["connections"].append(["mass.vv", "spring.v"]),
     r"connections\[2\]: output = 'mass.vv': component 'mass' has no variable 'vv'"),
    (lambda d: d["connections"].append(["mass.x", "spring.F"]),
     r"connections\[2\]: 'spring.F' is not an input \(causality 'output'\)"),
    (lambda d: d["connections"].append(["mass.F", "spring.v"]),
     r"connections\[2\]: 'mass.F' is not an output \(causality 'input'\)"),
    (lambda d: d["connections"].append(["mass.x", "spring.v"]),
     r"connections\[2\]: input 'spring.v' is already connected"),
    (lambda d: d["connections"].append(["pipe.x", "spring.v"]),
     r"connections\[2\]: output = 'pipe.x' names an unknown component 'pipe'"),
    (lambda d: d["connections"].append(["mass.n_sub", "spring.v"]),
     r"'mass.n_sub' is not an output"),
    (lambda d: d.update(macro_step=0.0), r"macro_step = 0.0 is outside the allowed range \(0, inf\)"),
    (lambda d: d.update(macro_step=-0.1), r"macro_step = -0.1 is outside the allowed range"),
    (lambda d: d.update(macro_step=0.3), r"stop_time - start_time = 1.0 s is not a whole number of "
                                         r"macro steps macro_step = 0.3 s"),
    (lambda d: d.update(stop_time=-1.0), r"stop_time = -1.0 must be greater than start_time = 0.0"),
    (lambda d: d.pop("stop_time"), r"stop_time is missing"),
    (lambda d: d.update(algorithm="newton"), r"algorithm = 'newton' is not allowed"),
    (lambda d: d.update(stop_tme=1.0), r"unknown key\(s\) \['stop_tme'\]"),
    (lambda d: d.update(order=["mass"]), r"order = \['mass'\] must list each component once"),
    (lambda d: d.update(outputs=["mass.F"]), r"outputs\[0\] = 'mass.F' is not a Real, Integer or Boolean output"),
    (lambda d: d["components"]["mass"]["parameters"].update(mm=1.0),
     r"components.mass.parameters.mm: component 'mass' has no variable 'mm'"),
    (lambda d: d["components"]["mass"]["parameters"].update(n_sub=2.5),
     r"components.mass.parameters.n_sub = 2.5: 'n_sub' is of type Integer"),
    (lambda d: d["components"]["mass"]["parameters"].update(m="heavy"),
     r"components.mass.parameters.m = 'heavy': 'm' is of type Real"),
    (lambda d: d["components"]["mass"]["parameters"].update(x=1.0),
     r"components.mass.parameters.x: only parameters and input start values can be set"),
    (lambda d: d["components"]["mass"]["parameters"].update(F=1.0),
     r"components.mass.parameters.F: input 'F' is connected"),
    (lambda d: d["components"]["spring"].update(fmu="missing.fmu"),
     r"components.spring.fmu = 'missing.fmu': no such file"),
    (lambda d: d["components"]["spring"].update(stiffness=3.0), r"components.spring: unknown key"),
    (lambda d: d["components"].update({"a.b": d["components"]["mass"]}),
     r"components.a.b: the component name must be an identifier"),
])
def test_system_validation_names_the_field(toy_fmus, change, match):
    with pytest.raises(SystemFileError, match=match):
        parse_system(_bad(toy_fmus, change), source="sys.toml")


def test_load_system_reads_toml_with_defaults(toy_fmus, tmp_path):
    (tmp_path / "fmus").mkdir()
    for name in ("toy_mass", "toy_spring"):
        (tmp_path / "fmus" / toy_fmus[name].name).write_bytes(toy_fmus[name].read_bytes())
    path = tmp_path / "s.toml"
    path.write_text("""
stop_time = 0.5
macro_step = 0.1
connections = [["mass.v", "spring.v"], ["spring.F", "mass.F"]]
[components.spring]
fmu = "fmus/ToySpring.fmu"
[components.mass]
fmu = "fmus/ToyMass.fmu"
parameters = { m = 3, n_sub = 2 }
""")
    system = load_system(path)
    assert system.algorithm == "gauss-seidel" and system.order == ("spring", "mass")   # file order
    assert system.n_steps == 5 and system.start_time == 0.0
    assert system.component("mass").fmu == (tmp_path / "fmus" / "ToyMass.fmu").resolve()
    assert system.outputs == (("spring", "F"), ("spring", "e"), ("mass", "x"), ("mass", "v"))
    path.write_text("stop_time = [")
    with pytest.raises(SystemFileError, match="cannot read the system file"):
        load_system(path)

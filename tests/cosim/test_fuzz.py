"""Property-based fuzzing of system files and parameter sets: every outcome is either a
run (with one of the master's statuses) or one clean SystemFileError / CosimError.

Budget ~20 s; on failure hypothesis prints the falsifying example and the blob that
replays it (``print_blob``); ``pytest --hypothesis-seed=N`` fixes the seed."""
import copy
import math

from hypothesis import HealthCheck, given, settings, strategies as st

from cosim_systems import oscillator
from drillcosim.cosim.master import CosimError, simulate
from drillcosim.cosim.system import SystemFileError, parse_system
from drillcosim.presets import chapter5
from drillcosim.systems.chapter5 import system_description

STATUSES = {"ok", "failed", "out_of_bounds", "interrupted"}
SETTINGS = dict(deadline=None, print_blob=True, derandomize=False,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

ANY = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
                st.lists(st.text(max_size=12), max_size=3), st.dictionaries(st.text(max_size=4),
                                                                           st.integers(), max_size=2))
TOP = ["start_time", "stop_time", "macro_step", "algorithm", "order", "outputs", "connections",
       "components", "limits", "bogus"]
NAMES = ["mass.x", "mass.v", "mass.F", "mass.m", "spring.F", "spring.v", "spring.k", "mass",
         "fail.y", "x.y", ".", ""]


@st.composite
def mutated_systems(draw, fmus):
    data = copy.deepcopy(oscillator(fmus, stop_time=1.0))
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["top", "param", "connection", "output", "limit", "drop"]))
        if kind == "top":
            data[draw(st.sampled_from(TOP))] = draw(ANY)
        elif kind == "param" and isinstance(data.get("components"), dict):
            comp = draw(st.sampled_from(sorted(data["components"]) or ["mass"]))
            spec = data["components"].setdefault(comp, {})
            if isinstance(spec, dict):
                params = spec.setdefault("parameters", {})
                if isinstance(params, dict):
                    params[draw(st.sampled_from(["m", "c", "x0", "n_sub", "k", "F", "x", "zz"]))] = draw(ANY)
        elif kind == "connection":
            data["connections"] = [[draw(st.sampled_from(NAMES)), draw(st.sampled_from(NAMES))]]
        elif kind == "output":
            data["outputs"] = draw(st.lists(st.sampled_from(NAMES), max_size=3))
        elif kind == "limit":
            data["limits"] = {draw(st.sampled_from(NAMES)): draw(st.lists(ANY, max_size=3))}
        else:
            data.pop(draw(st.sampled_from(TOP)), None)
    return data


def _outcome(data):
    """Parse and, when it parses and is short, run: the run's status, or the error text."""
    try:
        system = parse_system(data)
    except SystemFileError as err:
        assert str(err) and "\n" not in str(err)
        return "error"
    if system.n_steps > 50:
        return "parsed"
    try:
        run = simulate(system)
    except CosimError as err:
        assert str(err).startswith("component ")
        return "error"
    assert run.status in STATUSES and run.rows == len(run.time) >= 1
    return run.status


def test_fuzz_system_files(toy_fmus):
    @settings(max_examples=300, **SETTINGS)
    @given(mutated_systems(toy_fmus))
    def check(data):
        _outcome(data)

    check()


FACTORS = st.sampled_from([-1.0, 0.0, 1e-3, 0.5, 2.0, 1e3, math.nan, math.inf])


def test_fuzz_drill_string_parameter_sets(drill_fmus):
    base = system_description(chapter5(model="AST"), drill_fmus, 0.002)

    @settings(max_examples=150, **SETTINGS)
    @given(st.data())
    def check(draw):
        data = copy.deepcopy(base)
        for _ in range(draw.draw(st.integers(1, 3))):
            comp = draw.draw(st.sampled_from(["pipe", "bitrock", "bha"]))
            params = data["components"][comp]["parameters"]
            key = draw.draw(st.sampled_from(sorted(params)))
            value = params[key]
            if isinstance(value, str):
                params[key] = draw.draw(st.sampled_from(["", "x", "AST", "BM", "delay", "[]"]))
            elif isinstance(value, int):
                params[key] = draw.draw(st.sampled_from([-1, 0, 1, 2, 10**4]))
            else:
                params[key] = value * draw.draw(FACTORS)
        _outcome(data)

    check()

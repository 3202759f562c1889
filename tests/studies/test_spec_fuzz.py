"""Property-based fuzzing of study specifications: any data either parses into a valid
spec or raises one ParameterError, on one line, naming a key the data gave.

Specs are drawn from the real vocabulary (families, preset keywords, dotted fields, run
settings, KPIs, grid shapes) mixed with unknown names and values of every kind (NaN,
inf, negative, strings, lists, None, booleans), so that both branches are reached.
Parsing builds every grid point and its steady state, and runs nothing; the budget is
a few seconds (``max_examples`` below).  On failure hypothesis prints the failing
example and the seed to reproduce it (``--hypothesis-seed``).
"""
import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drillcosim.fmus.common.validation import ParameterError
from drillcosim.studies.spec import (FAMILIES, KPI_NAMES, RUN_DEFAULTS, SOLVERS, StudySpec,
                                     parse_spec)

NAMES = sorted({"model", "L", "rock", "H_0", "rpm", "W_0", "Theta_deg", "Delta", "H_over_b",
                "n_layers", "pipe.k_a", "pipe.L", "pipe.dt", "bha.K_b", "bha.beta_deg",
                "bha.M_a", "bitrock.bit.l_n", "bitrock.bit.b", "bitrock.n_theta", "rig.H_0",
                "stabilizer.mu_w", "stabilizer.Theta_deg", "rock.mu", "rock.epsilon",
                "tag.design", "bha.K_bb", "pipe", "rock.", "hookload", ""}
               | {k for d in RUN_DEFAULTS.values() for k in d})
def mostly(good, bad):
    """``good`` about four times in five, else ``bad``: deep branches get reached."""
    return st.integers(0, 4).flatmap(lambda i: good if i else bad)


VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=1e-3, max_value=2e6),          # mostly inside the ranges
    st.integers(min_value=-3, max_value=300),
    st.sampled_from(["BM", "AST", "ASTX", "stop", "no_cut", "", "1e3"]),
    st.none(), st.booleans(), st.lists(st.floats(0.0, 10.0), max_size=2),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=1))
AXES = st.dictionaries(st.sampled_from(NAMES),
                       mostly(st.lists(VALUES, min_size=1, max_size=3), VALUES), max_size=2)
SPECS = st.fixed_dictionaries(
    {"family": mostly(st.sampled_from(FAMILIES), VALUES)},
    optional={
        "name": st.text(max_size=5),
        "solver": mostly(st.sampled_from(SOLVERS), VALUES),
        "kpis": mostly(st.lists(st.sampled_from(sorted({k for v in KPI_NAMES.values()
                                                           for k in v}) + ["speed"]),
                                   max_size=3), VALUES),
        "fixed": mostly(st.dictionaries(st.sampled_from(NAMES), VALUES, max_size=3), VALUES),
        "run": mostly(st.dictionaries(st.sampled_from(sorted(
            {k for d in RUN_DEFAULTS.values() for k in d} | {"t_stop"})), VALUES, max_size=2),
            VALUES),
        "grid": mostly(st.fixed_dictionaries({}, optional={
            "product": AXES, "zip": mostly(st.lists(AXES, max_size=2), VALUES)}), VALUES),
        "series": mostly(st.fixed_dictionaries({}, optional={
            "every": VALUES, "where": mostly(st.lists(st.dictionaries(
                st.sampled_from(NAMES), VALUES, max_size=1), max_size=1), VALUES),
            "all": VALUES}), VALUES),
    })


def _keys(data, out):
    """Every key of nested data: the names an error may point at."""
    if isinstance(data, dict):
        for k, v in data.items():
            out.add(str(k))
            _keys(v, out)
    elif isinstance(data, list):
        for v in data:
            _keys(v, out)
    return out


@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(SPECS)
def test_any_spec_is_valid_or_one_clear_error_naming_a_key(data):
    try:
        spec = parse_spec(data)
    except ParameterError as err:
        text = str(err)
        assert "\n" not in text, text
        named = _keys(data, set()) - {""}
        if data["family"] in FAMILIES:       # always given: it names nothing unless wrong
            named.discard("family")
        assert any(k in text for k in named), text
        return
    assert isinstance(spec, StudySpec)
    tasks = spec.tasks()
    assert len(tasks) == len(spec.points()) >= 1
    for t in tasks:                        # every value that reached a system is finite
        for name, value in t.settings.items():
            if isinstance(value, float):
                assert math.isfinite(value), (name, value)

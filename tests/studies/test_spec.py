"""Study specifications: grids, keys, and bad specs rejected before any run, naming the field."""
import math

import pytest

from drillcosim.fmus.common.validation import ParameterError
from drillcosim.app.cli import main
from drillcosim.studies.builtin import BUILTIN, builtin_spec
from drillcosim.studies.spec import parse_spec

BASE = dict(name="s", family="chapter5", fixed={"H_0": 56.6e3}, run={"t_end": 4.0, "t_start": 2.0})


def spec(**grid):
    return parse_spec({**BASE, "grid": grid})


def test_product_and_zip_axes():
    s = spec(product={"model": ["BM", "AST"], "rpm": [30.0, 60.0, 120.0]},
             zip=[{"L": [700.0, 1500.0], "rock": [60e6, 120e6]}])
    pts = s.points()
    assert len(pts) == 2 * 3 * 2
    assert {(p["L"], p["rock"]) for p in pts} == {(700.0, 60e6), (1500.0, 120e6)}
    assert s.axes == ("model", "rpm", "L", "rock")


def test_fields_degrees_and_run_settings_reach_the_system():
    s = spec(product={"bha.beta_deg": [30.0], "pipe.k_a": [0.4], "rock.mu": [0.8],
                      "t_end": [6.0]})
    (task,) = s.tasks()
    assert task.system.bha.beta == pytest.approx(math.radians(30.0), rel=1e-15)
    assert task.system.pipe.k_a == 0.4
    assert task.system.bitrock.layers[0].mu == 0.8
    assert task.settings["t_end"] == 6.0 and task.settings["t_start"] == 2.0


def test_key_is_the_hash_of_the_full_parameter_set():
    a = spec(product={"rpm": [60.0, 120.0]}).tasks()
    b = parse_spec({**BASE, "fixed": {"H_0": 56.6e3, "rpm": 60.0}}).tasks()
    c = spec(product={"rpm": [60.0], "tag.label": ["x"]}).tasks()   # tags are not parameters
    assert a[0].key == b[0].key == c[0].key
    assert a[0].key != a[1].key
    longer = parse_spec({**BASE, "run": {"t_end": 5.0, "t_start": 2.0}}).tasks()[0]
    assert longer.key != b[0].key


def test_spec_round_trips_through_plain_data():
    s = builtin_spec("ch5_robustness")
    again = parse_spec(s.to_dict())
    assert [t.key for t in again.tasks()] == [t.key for t in s.tasks()]


def test_builtin_studies_are_valid():
    sizes = {name: len(builtin_spec(name).points()) for name in BUILTIN}
    assert sizes["ch5_tuning"] == 4 * 4 * 3 * 3
    assert sizes["ch4_layers"] == 2 * 2 * 10


@pytest.mark.parametrize("grid, fixed, field", [
    ({"product": {"bha.K_bb": [1.0]}}, {}, "bha.K_bb"),                 # unknown field
    ({"product": {"hookload": [1.0]}}, {}, "hookload"),                 # unknown parameter
    ({"product": {"rpm": []}}, {}, "grid.product.rpm"),                 # empty axis
    ({"zip": [{}]}, {}, "grid.zip[0]"),                                 # empty zip group
    ({"zip": [{"L": [700.0, 1000.0], "rock": [60e6]}]}, {}, "grid.zip[0]"),  # ragged zip
    ({"product": {"bha.beta_deg": [30.0, 95.0]}}, {}, "BHAParams.beta"),  # out of range
    ({"product": {"L": [-5.0]}}, {}, "DrillPipeParams.L"),
    ({"product": {"rock": [0.0]}}, {}, "RockLayer.epsilon"),
    ({"product": {"model": ["XX"]}}, {}, "model"),
    ({}, {"H_0": 500e3}, "RigInputs.H_0"),                               # bit off bottom
    ({"product": {"t_start": [10.0]}}, {}, "run.t_start"),               # window after t_end
])
def test_bad_specs_are_rejected_naming_the_field(grid, fixed, field):
    with pytest.raises(ParameterError, match=field.replace("[", r"\[").replace("]", r"\]")):
        parse_spec({**BASE, "fixed": {**BASE["fixed"], **fixed}, "grid": grid})


@pytest.mark.parametrize("data, field", [
    ({"family": "chapter9"}, "family"),
    ({"kpis": ["speed"]}, "kpis"),
    ({"run": {"t_end": 4.0, "t_stop": 1.0}}, "run.t_stop"),
    ({"solver": "cosim", "family": "chapter2"}, "solver"),
    ({"grids": {}}, "grids"),
])
def test_bad_top_level_keys(data, field):
    with pytest.raises(ParameterError, match=field):
        parse_spec({**BASE, **data})


def test_cli_rejects_a_bad_spec_before_any_run(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('family = "chapter5"\n[grid.product]\n"bha.beta_deg" = [30.0, 120.0]\n')
    store = tmp_path / "store"
    assert main(["study", str(bad), "--store", str(store), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "BHAParams.beta" in err and err.count("\n") == 1
    assert not store.exists()

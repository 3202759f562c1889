"""The public API of the package drillcosim: import-cheap, every name resolves, and the
wrappers of the model families run (the co-simulation equal to the monolithic solver)."""
import subprocess
import sys

import numpy as np

import drillcosim as dc


def test_import_is_cheap():
    code = ("import sys, drillcosim; heavy = [m for m in ('numpy', 'numba', 'fmpy', 'pandas') "
            "if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_public_name_resolves():
    assert set(dir(dc)) == set(dc.__all__)
    for name in dc.__all__:
        assert getattr(dc, name) is not None, name
    import pytest
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        dc.nope


def test_simulate_functions_of_each_model_family(drill_fmus, tmp_path):
    system = dc.chapter5(model="BM")
    mono = dc.simulate_chapter5(system, 0.05)
    path = dc.write_system_file(dc.system_description(system, drill_fmus, 0.05), tmp_path / "s.toml")
    run = dc.cosimulate(path, out_dir=tmp_path / "out")
    back = dc.read_results(tmp_path / "out")
    assert mono.ok and run.ok and run.valid and back.rows == len(mono.time) == 51
    np.testing.assert_array_equal(back.time, mono.time)
    for name, column in back.values.items():   # bit for bit, through the streamed record
        np.testing.assert_array_equal(column, mono.values[name], err_msg=name)
    assert dc.simulate_lumped(dc.chapter2(model="BM"), 0.1).ok

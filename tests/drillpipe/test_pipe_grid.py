"""Grid of the drill-pipe PDEs: cell counts, Courant numbers, CFL rejection."""
import dataclasses

import pytest

from drillcosim.fmus.common.validation import ParameterError
from drillcosim.fmus.drillpipe.grid import pipe_grid
from drillcosim.fmus.drillpipe.params import DrillPipeParams


@pytest.mark.parametrize("L, N_a", [(700.0, 140), (1000.0, 200), (1500.0, 300)])
def test_default_axial_grid_runs_at_courant_one(L, N_a):
    g = pipe_grid(DrillPipeParams(L=L))
    assert g.N_a == N_a and g.C_a == 1.0 and g.dx_a == pytest.approx(5.0, rel=1e-14)


def test_default_torsional_grid_is_the_finest_within_cfl():
    p = DrillPipeParams()
    g = pipe_grid(p)
    assert g.N_t == 322
    assert g.C_t == pytest.approx(p.c_t * p.dt * 322 / p.L, rel=1e-15)
    assert g.C_t < 1.0 < p.c_t * p.dt * (g.N_t + 1) / p.L  # one more cell breaks CFL


def test_dt_matched_to_torsional_cells_gives_exact_torsion():
    p0 = DrillPipeParams()
    p = dataclasses.replace(p0, dt=p0.L / (p0.c_t * 300))
    g = pipe_grid(p, N_t=300)
    assert g.C_t == 1.0 and g.C_a < 1.0


def test_nodes_span_the_pipe():
    g = pipe_grid(DrillPipeParams())
    assert g.x_a[0] == 0.0 and g.x_a[-1] == pytest.approx(1000.0, rel=1e-15)
    assert len(g.x_t) == g.N_t + 1


@pytest.mark.parametrize("kw, family", [({"N_a": 201}, "axial"), ({"N_t": 323}, "torsional")])
def test_cfl_violation_names_family_value_and_range(kw, family):
    with pytest.raises(ParameterError, match=rf"^{family} Courant number .* = 1\.00\d* is outside "
                                             r"the allowed range \(0, 1\]$"):
        pipe_grid(DrillPipeParams(), **kw)


def test_time_step_longer_than_travel_time_is_rejected():
    with pytest.raises(ParameterError, match=r"axial Courant number .*N = 1\) = 1\.5 is outside"):
        pipe_grid(DrillPipeParams(dt=0.3))  # c_a dt = 1500 m > L even with one cell


@pytest.mark.parametrize("N", [0, 2.5, True])
def test_cell_count_must_be_a_positive_integer(N):
    with pytest.raises(ParameterError, match=r"PipeGrid\.N_a = "):
        pipe_grid(DrillPipeParams(), N_a=N)


def test_grids_beyond_the_cell_bound_are_refused():
    """dt = 1 us over 15 km of aluminium-soft pipe would need 7.5e7 cells per family."""
    import pytest
    from drillcosim.fmus.common.validation import ParameterError
    from drillcosim.fmus.drillpipe.grid import MAX_CELLS, pipe_grid
    from drillcosim.fmus.drillpipe.params import DrillPipeParams
    p = DrillPipeParams(L=15000.0, dt=1e-6, E=1e9, G=1e9, rho=25000.0)
    with pytest.raises(ParameterError, match=rf"PipeGrid.N_a = \d+ cells .* \[1, {MAX_CELLS}\]"):
        pipe_grid(p)
    with pytest.raises(ParameterError, match=r"PipeGrid.N_t = 2000000 cells"):
        pipe_grid(DrillPipeParams(), N_a=200, N_t=2 * 10**6)

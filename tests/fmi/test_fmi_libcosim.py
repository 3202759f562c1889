"""libcosim (an independent FMI master) gives the master's Jacobi results."""
import numpy as np
import pytest

from drillcosim.cosim.libcosim import simulate_libcosim
from drillcosim.cosim.master import simulate
from drillcosim.cosim.system import parse_system
from toy_mass import mass_substeps

H_NS, N = 50_000_000, 20   # macro step 0.05 s in libcosim's integer nanoseconds


def system(fmus, t_fail=99.0, algorithm="jacobi"):
    return parse_system(dict(
        stop_time=N * H_NS / 1e9, macro_step=H_NS / 1e9, algorithm=algorithm,
        components={"mass": {"fmu": str(fmus["toy_mass"]), "parameters": {"n_sub": 3, "m": 1.5}},
                    "spring": {"fmu": str(fmus["toy_spring"]), "parameters": {"e0": 0.2}},
                    "fail": {"fmu": str(fmus["toy_fail"]), "parameters": {"t_fail": t_fail}}},
        connections=[["mass.v", "spring.v"], ["spring.F", "mass.F"], ["mass.x", "fail.u"]],
        outputs=["mass.x", "mass.v", "spring.F", "spring.e", "fail.u_last", "fail.y"]))


def jacobi_loop(steps):
    """The Jacobi scheme of the toy oscillator (m = 1.5, e0 = 0.2) with the given step sizes."""
    state, e, k = np.array([0.1, 0.0]), 0.2, 8.0
    rows = []
    for dt in steps:
        v_old = state[1]
        mass_substeps(state, -k * e, 1.5, 0.5, dt, 3)
        e += dt * v_old
        rows.append([state[0], state[1], -k * e, e])
    return np.array(rows)


def test_libcosim_runs_the_jacobi_scheme_on_its_time_grid(toy_fmus):
    theirs = simulate_libcosim(system(toy_fmus))
    assert theirs.ok, theirs.message
    t = np.arange(N + 1) * H_NS / 1e9   # libcosim's double time points, (k h_ns) / 1e9
    np.testing.assert_array_equal(theirs.values["fail.y"], t[1:])
    got = np.column_stack([theirs.values[k] for k in ("mass.x", "mass.v", "spring.F", "spring.e")])
    np.testing.assert_array_equal(got, jacobi_loop(np.diff(t)))   # dt_k = t_{k+1} - t_k


def test_libcosim_gives_the_masters_jacobi_results(toy_fmus):
    ours = simulate(system(toy_fmus))
    theirs = simulate_libcosim(system(toy_fmus))
    np.testing.assert_array_equal(theirs.time, ours.time[1:])
    for name in ("mass.x", "mass.v", "spring.F", "spring.e", "fail.u_last", "fail.y"):
        # the masters differ only by the ulp-level step sizes above; 20 steps of an
        # O(1)-conditioned linear scheme amplify that to well below 1e-13 (relative to the
        # signal's scale 0.2)
        np.testing.assert_allclose(theirs.values[name], ours.values[name][1:], rtol=0,
                                   atol=1e-13 * 0.2, err_msg=name)


def test_libcosim_failure_keeps_the_rows_so_far(toy_fmus):
    theirs = simulate_libcosim(system(toy_fmus, t_fail=0.5))
    assert theirs.status == "failed" and "fail" in theirs.message, theirs.message
    assert len(theirs.time) == 10   # t_1 .. t_10; the step from t_10 = 0.5 s failed


def test_gauss_seidel_is_not_run_as_jacobi(toy_fmus):
    with pytest.raises(ValueError, match="libcosim's fixed-step algorithm is Jacobi"):
        simulate_libcosim(system(toy_fmus, algorithm="gauss-seidel"))

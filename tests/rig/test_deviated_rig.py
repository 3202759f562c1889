"""The rig plug-ins on a surveyed pipe: the top drive in the co-simulation equals the
monolithic solver's bit for bit on a path that builds, holds and drops back to vertical
(BhaAst, the monolithic solver's BHA, is vertical), and starts at the surveyed string's
steady surface torque; the drawworks in "wob" mode takes the string's weight along the
path, not its vertical weight."""
import dataclasses
import math

import numpy as np
import pytest

from drillcosim.cosim.master import simulate as cosimulate
from drillcosim.cosim.system import parse_system
from drillcosim.fmus.common.validation import ParameterError
from drillcosim.fmus.drillpipe import survey as S
from drillcosim.presets import chapter5
from drillcosim.solvers.steady_state import steady_state
from drillcosim.systems.chapter5 import pipe_start, rig_defaults, system_description

# build to 30 deg, hold, drop back to vertical above the bit (tests/system/test_deviated_composition.py)
S_WELL = S.survey([0.0, 200.0, 400.0, 600.0, 800.0, 1000.0], [0.0, 0.0, 30.0, 30.0, 0.0, 0.0])
# chosen: one period 2 pi / omega_s = 2.06 s of the string's stick-slip mode, as
# tests/rig/test_monolithic_topdrive.py
T_END = 2.1


def _s_well(model):
    s = chapter5(model=model)
    return dataclasses.replace(s, pipe=dataclasses.replace(s.pipe, survey=S.survey_json(S_WELL)))


@pytest.mark.parametrize("model", ["BM", "AST"])
@pytest.mark.parametrize("controller", ["stiff", "softtorque"])
def test_surveyed_monolithic_topdrive_equals_cosimulation(topdrive_parity, controller, model):
    s = _s_well(model)
    ref = topdrive_parity(s, {"controller": controller}, T_END)
    # the top drive starts at the surveyed string's steady surface torque (wall friction
    # included), T_m = ki I_0 = T0_init, not at the vertical string's T_00
    ss = steady_state(s.pipe, s.bha, s.bitrock, s.rig)
    T_0 = pipe_start(s, ss)[1]
    assert T_0 > 1.1 * ss.T_00
    assert ref.values["topdrive.T_m"][0] == pytest.approx(T_0, rel=1e-12)


def _tvd(survey, L, n=20001):
    """True vertical depth at MD = L: the trapezoid integral of cos I along the path."""
    s = np.linspace(0.0, L, n)
    return float(np.trapezoid(np.cos(S.sample(survey, s).inc), s))


@pytest.mark.parametrize("inclination", [30.0, 60.0])
def test_drawworks_wob_takes_the_string_weight_along_the_path(inclination):
    """W_string is the buoyed weight along the path, w_b TVD + W_g cos I_L, less a wall drag
    and damping bounded by k_a rho A V_0 L + f_a (W_string D + w_b L) (steady_profile with
    f_a = mu_s V_0 / |u|, N <= |T| kappa + w_b, D the total dogleg [rad]); W_set is then
    the bit's steady weight W_b0, to the change of that drag between on and off bottom,
    <= 2 f_a W_b0 D.  Both bounds derived before the numbers were seen.  A first version
    also asked the vertical weight to lie 50 drag bounds away (a guess, not derived); at
    30 deg it lies 26 away (59.5 kN against 2.3 kN), and the check is now that it lies
    outside the derived band."""
    s = chapter5(model="AST", inclination_deg=inclination)
    p = s.pipe
    ss = steady_state(p, s.bha, s.bitrock, s.rig)
    dw = rig_defaults(s, ss)[1]
    H_0 = pipe_start(s, ss)[0]
    survey = S.parse_survey(p.survey)
    w_b = p.B_F * p.rho * p.A * p.g
    W_g = s.bha.M * s.bha.g
    cos_L = math.cos(math.radians(inclination))
    dogleg = math.radians(inclination)
    f_a = p.mu_s * ss.V_0 / math.hypot(ss.V_0, p.r_po * ss.Omega_0)
    weight = w_b * _tvd(survey, p.L) + W_g * cos_L
    drag = p.k_a * p.rho * p.A * ss.V_0 * p.L + f_a * (dw["W_string"] * dogleg + w_b * p.L)
    band = (weight - drag, weight + 1e-6 * weight)
    assert band[0] <= dw["W_string"] <= band[1]
    # the vertical string's weight, w_b MD + W_g, lies outside that band
    assert w_b * p.L + W_g > band[1]
    W_b0 = W_g - s.rig.H_0    # C.7: the bit's steady weight (BHA weight less the thesis's H_0)
    assert abs(dw["W_set"] - W_b0) <= 2.0 * f_a * W_b0 * dogleg
    assert dw["H_init"] == H_0 and dw["H_max"] == dw["W_string"]


def test_drawworks_wob_holds_the_prescribed_hook_load(rig_fmus):
    """60 deg build-and-hold, BhaLumped: the drawworks' H_0 = W_string - W_set is the
    prescribed hook-load of pipe_start up to one rounding of each subtraction (2 ulp of
    W_string), so the run is the prescribed run to within what that perturbation can grow
    to in 0.5 s (rtol 1e-9, chosen before the run: the perturbation is ~1e-16 relative)."""
    s = chapter5(model="AST", inclination_deg=60.0)
    t_end = 0.5
    base = cosimulate(parse_system(system_description(s, rig_fmus, t_end, bha="lumped")))
    rig = cosimulate(parse_system(system_description(s, rig_fmus, t_end, bha="lumped",
                                                     drawworks={})))
    assert base.ok and rig.ok, rig.message
    ss = steady_state(s.pipe, s.bha, s.bitrock, s.rig)
    H_0 = pipe_start(s, ss)[0]
    W_string = rig_defaults(s, ss)[1]["W_string"]
    assert np.all(np.abs(rig.values["drawworks.H_0"] - H_0) <= 2 * np.spacing(W_string))
    assert not rig.values["drawworks.saturated"].any()
    for name, values in base.values.items():
        np.testing.assert_allclose(rig.values[name], values, rtol=1e-9, atol=1e-9 * np.abs(values).max(),
                                   err_msg=name)


def test_drawworks_cannot_push_a_horizontal_string(rig_fmus):
    """At 90 deg on the study's path the string's weight along the path is less than the
    bit's weight, so the hook-load would push (H_0 < 0); the drawworks' hook cannot push
    (H_init >= 0), and the system is refused naming the field."""
    s = chapter5(model="AST", inclination_deg=90.0)
    ss = steady_state(s.pipe, s.bha, s.bitrock, s.rig)
    assert pipe_start(s, ss)[0] < 0.0
    with pytest.raises(ParameterError, match="H_init"):
        parse_system(system_description(s, rig_fmus, 0.1, bha="lumped", drawworks={}))

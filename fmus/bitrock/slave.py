"""FMU slave of the bit-rock interface: depth of cut and interface laws (chapters 3-5).

Inputs: the bit kinematics V_b, Omega_b, U_b, Phi_b (BHA -> bit-rock) and the wear-flat
force and torque W_f, T_f that the BHA's implicit step realized.  Outputs: cutting force
and torque W_c, T_c, the wear-flat bounds W_f_max, f_ratio (bit-rock -> BHA), and the
depth of cut d, W_b, T_b (5.7), MSE, layer index k* and engagement Z_b (4.8).

Rock: homogeneous (epsilon, sigma, mu), or layered with ``layers`` a JSON list of
{"thickness": m, "epsilon": Pa, "sigma": Pa, "mu": -} objects, top first (the last one
may omit its thickness: unbounded).  The initial state is steady drilling at V_ss,
Omega_ss (C.5) with the bit at depth U_ss.  A macro step h is taken in sub-steps of at
most the internal step dt (:class:`Substeps`: k steps dt for h = k dt, else ceil(h / dt)
equal sub-steps); inside it the velocities are held and the positions extrapolated with
them.
Delay model: ``backward`` chooses what backward rotation does (drillcosim.fmus.bitrock.stepper):
"stop" refuses the step (fmi2Discard), "no_cut" cuts nothing behind the cut front.
"""
from __future__ import annotations

import json
import math

import numpy as np

from .params import BitParams, BitRockParams, RockLayer
from .delay import DelayHistoryTooShort
from .transport import SubstepBoundError
from .stepper import BR_BACKWARD, BitRockStepper
from ..common.fmi import DefaultExperiment, SteppedSlave, Var, build_params, parameter_vars
from ..common.substeps import Substeps, warm_up
from ..common.validation import ParameterError

_ROCK = RockLayer()
DT = 1e-3
"""Default internal step [s] (chosen: the drill pipe's PDE step, so that in the chapter-5
composition a macro step of one PDE step is one step here)."""


def rock_layers(params: dict) -> tuple:
    """The RockLayer tuple from the slave's rock parameters (see the module doc)."""
    text = params["layers"].strip()
    if not text:
        return (RockLayer(epsilon=params["epsilon"], sigma=params["sigma"], mu=params["mu"]),)
    try:
        rows = json.loads(text)
    except json.JSONDecodeError as err:
        raise ParameterError(f"bitrock.layers = {text!r} is not JSON ({err})") from None
    if not isinstance(rows, list) or not rows:
        raise ParameterError(f"bitrock.layers = {text!r} must be a non-empty JSON list")
    return tuple(RockLayer(**{"thickness": math.inf, **row}) for row in rows)


class BitRockComponent:
    """Stepper adapter over :class:`drillcosim.fmus.bitrock.stepper.BitRockStepper`."""

    inputs = ("V_b", "Omega_b", "U_b", "Phi_b", "W_f", "T_f")
    outputs = ("W_c", "T_c", "W_f_max", "f_ratio", "d", "W_b", "T_b", "MSE", "layer", "Z_b",
               "bounce_steps", "t_n", "lag")

    def __init__(self, params: dict):
        bit = build_params(BitParams, params, "bit.")
        p = BitRockParams(bit=bit, layers=rock_layers(params), doc_model=params["doc_model"],
                          n_theta=params["n_theta"])
        self.dt = params["dt"]
        self.substeps = Substeps("bitrock", self.dt)
        self.br = BitRockStepper(p, params["V_ss"], params["Omega_ss"], U_0=params["U_ss"],
                                 backward=params["backward"])
        # the delay's history is a time grid too: it must hold the initial delay
        self.min_step = (self.substeps.min_step if self.br.transport else
                         max(self.substeps.min_step, self.br.delay.min_step()))
        self.y = self.br.y   # the stepper's output vector is the component's
        self.state_fields = self.br.state_fields()
        warm_up(self, self.dt, np.array([params["V_ss"], params["Omega_ss"], params["U_ss"],
                                         0.0, 0.0, 0.0]))

    def step(self, t, dt, u):
        m, length, message = self.substeps.split(t, dt)
        if not m:
            return False, message
        try:
            done, status = self.br.advance(length, u, m)
        except (DelayHistoryTooShort, SubstepBoundError) as err:
            return False, str(err)
        if status == BR_BACKWARD:
            return False, (f"bitrock at t = {t + (done - 1) * length!r} s: backward rotation, "
                           f"the bit {self.br.lag:.3g} rad behind its cut front (excluded by "
                           f"the laws 2.6 / 4.9; backward = 'no_cut' cuts nothing there)")
        return True, ""


class BitRock(SteppedSlave):
    description = "Bit-rock interface: depth of cut (transport PDE or delay) and interface laws"
    # stopTime chosen: two blade passages 2 pi / (n Omega_ss) at the default rotation (1.05 s
    # each for n = 6, 1 rad/s): a bit turning at that speed carries its cut surface across
    # the blade spacing twice
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=DT)
    variables = (
        *parameter_vars(BitParams, "bit."),
        Var.parameter("epsilon", _ROCK.epsilon, "Pa", "intrinsic specific energy (homogeneous rock)"),
        Var.parameter("sigma", _ROCK.sigma, "Pa", "wear-flat contact pressure (homogeneous rock)"),
        Var.parameter("mu", _ROCK.mu, "-", "wear-flat friction coefficient (homogeneous rock)"),
        Var.parameter("layers", "", "", "layered rock as JSON (see the FMU documentation); "
                      "empty: homogeneous"),
        Var.parameter("doc_model", "transport", "", "depth of cut: transport (5.13) or delay (2.7)"),
        Var.parameter("n_theta", BitRockParams().n_theta, "-", "cut-surface cells (5.44)"),
        Var.parameter("dt", DT, "s", "internal time step"),
        Var.parameter("V_ss", 0.0, "m/s", "initial steady axial bit velocity"),
        Var.parameter("Omega_ss", 1.0, "rad/s", "initial steady bit rotation speed"),
        Var.parameter("U_ss", 0.0, "m", "initial bit depth (end of the steady history)"),
        Var.parameter("backward", "stop", "", "delay model, backward rotation: stop or no_cut"),
        Var.input("V_b", 0.0, "m/s", "axial bit velocity"),
        Var.input("Omega_b", 0.0, "rad/s", "angular bit velocity"),
        Var.input("U_b", 0.0, "m", "axial bit position (layer engagement, 4.8)"),
        Var.input("Phi_b", 0.0, "rad", "bit angle (delay model, 2.8)"),
        Var.input("W_f", 0.0, "N", "wear-flat contact force realized by the BHA"),
        Var.input("T_f", 0.0, "N m", "wear-flat friction torque realized by the BHA"),
        Var.output("W_c", 0.0, "N", "cutting force (5.11a / 4.10)"),
        Var.output("T_c", 0.0, "N m", "cutting torque (5.11b / 4.9)"),
        Var.output("W_f_max", 0.0, "N", "largest wear-flat contact force (5.8a / 4.13)"),
        Var.output("f_ratio", 0.0, "m", "friction ratio bound |T_f| <= f_ratio W_f (5.8b / 4.20)"),
        Var.output("d", 0.0, "m", "total depth of cut d = n d_n (5.16)"),
        Var.output("W_b", 0.0, "N", "weight on bit W_c + W_f (5.7a)"),
        Var.output("T_b", 0.0, "N m", "torque on bit T_c + T_f (5.7b)"),
        Var.output("MSE", 0.0, "Pa", "specific energy 2 T_b / (a^2 d) (3.26); 0 while d <= 0"),
        Var.output("layer", 1, "", "layer index k* of the bit's lowest point (4.8)"),
        Var.output("Z_b", 0.0, "m", "engagement in layer k* (4.8)"),
        Var.output("bounce_steps", 0, "", "internal steps in bit bounce so far (d < -BOUNCE_TOL)"),
        Var.output("t_n", 0.0, "s", "delay t_n (2.8; delay model)"),
        Var.output("lag", 0.0, "rad", "angle behind the cut front (delay model, backward rotation)"),
    )

    def make_stepper(self, params):
        return BitRockComponent(params)

"""Parameters of the rig components: the top drive with its speed controller and the
drawworks' auto-driller.  Defaults are those of the chapter-5 nominal string (Table B.3,
Sec. 5.4) where the rig meets it."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..common.validation import ParameterError, Validated, check_range, param
from .tuning import first_mode_frequency, softtorque_gains, stiff_gains

CONTROLLERS = ("stiff", "softtorque", "ztorque")
MODES = ("wob", "rop")
DERIVE = -1.0
"""Sentinel of kp and ki: derive the gain from the controller's tuning rule
(:meth:`TopDriveParams.gains`)."""

# Table B.3 drill pipe and BHA of chapter 5 (the default string, L = 1000 m, Sec. 5.4)
_RHO, _G, _L = 8000.0, 77e9, 1000.0
_J_P = 0.5 * math.pi * (0.067 ** 4 - 0.056 ** 4)
_C_T = math.sqrt(_G / _RHO)
_Z = _J_P * _G / _C_T                                                # 402.2 N m s/rad
_J_BHA = _RHO * (113.1 + 40.9) * 0.5 * math.pi * (0.083 ** 4 - 0.038 ** 4)   # 87.8 kg m2
_OMEGA_S = first_mode_frequency(_L, _C_T, _RHO * _J_P * _L, _J_BHA)   # 3.05 rad/s
_W_G = _RHO * math.pi * (0.083 ** 2 - 0.038 ** 2) * (113.1 + 40.9) * 9.81   # 206.7 kN
_H_0 = 56.6e3   # Sec. 5.4 nominal hook-load

_GAIN = ("chosen: -1 derives it from the controller's rule (stiff: 50 Z and kp^2 / (4 J_td); "
         "softtorque: Z and omega_s^2 J_td, SPE/IADC 119660; ztorque: the stiff inner loop)")


@dataclass(frozen=True)
class TopDriveParams(Validated):
    """Top-drive rotor J_td driven by a motor torque T_m from a PI speed controller; the
    pipe's surface torque T_0 loads it: J_td dOmega_0/dt = T_m - T_0 (kernels.topdrive_steps).

    ``controller``: "stiff" (conventional: high gains, nearly a velocity source),
    "softtorque" (Kyllingstad and Nessjoen, SPE/IADC 119660, 2009) or "ztorque" (Dwars,
    SPE/IADC 173037, 2015: the commanded speed lowered by the torque's fluctuation over Z).
    """

    controller: str = param("stiff", "-", "chosen: the conventional rig, the thesis's "
                            "prescribed speed (5.5b)", choices=CONTROLLERS)
    J_td: float = param(2000.0, "kg m2", "chosen: the order of a top drive's inertia at the "
                        "quill (motor inertia times the gear ratio squared, 10^3 kg m2)",
                        lo=0.0, lo_open=True, hi=1e6, bounds="chosen: 500 times the default")
    kp: float = param(DERIVE, "N m s/rad", _GAIN, lo=DERIVE, hi=1e12,
                      bounds="chosen: -1 (derive) or a gain >= 0")
    ki: float = param(DERIVE, "N m/rad", _GAIN, lo=DERIVE, hi=1e15,
                      bounds="chosen: -1 (derive) or a gain >= 0")
    T_max: float = param(50e3, "N m", "chosen: the order of a land-rig top drive's continuous "
                         "torque (tens of kN m), far above the chapter-5 surface torque",
                         lo=0.0, lo_open=True, hi=1e7, bounds="chosen: 200 times the default")
    Z: float = param(_Z, "N m s/rad", "Table B.3: pipe impedance J G / c_t = 402.2",
                     lo=0.0, lo_open=True, hi=1e7, bounds="chosen: a pipe of at most 1 m diameter")
    omega_s: float = param(_OMEGA_S, "rad/s", "tuning.first_mode_frequency of the Table B.3 "
                           "string, L = 1000 m (Sec. 5.4): 3.05", lo=0.0, lo_open=True, hi=1e3,
                           bounds="chosen: above 1e3 rad/s no torsional stick-slip mode")
    tau_f: float = param(5.0, "s", "chosen: 2.4 periods 2 pi / omega_s of the default string, "
                         "so the filter keeps the mean torque and passes the stick-slip waves",
                         lo=0.0, lo_open=True, hi=1e4, bounds="chosen: a filter slower than hours holds nothing")
    dt: float = param(1e-3, "s", "chosen: the pipe's PDE step (DrillPipeParams.dt)",
                      lo=1e-6, hi=1.0, bounds="chosen: as the pipe's step")
    Omega_init: float = param(2.0 * math.pi, "rad/s", "Sec. 5.4: 60 rpm", lo=-1e3, hi=1e3,
                              bounds="chosen: 10^4 rpm")
    T0_init: float = param(0.0, "N m", "chosen: at rest; the compositions pass the steady "
                           "surface torque (Appendix C.1)", lo=-1e7, hi=1e7,
                           bounds="chosen: 200 times T_max's default")

    def _check(self):
        for name in ("kp", "ki"):
            value = getattr(self, name)
            if value != DERIVE and value < 0.0:
                raise ParameterError(f"TopDriveParams.{name} = {value!r} is neither -1 (derive) "
                                     f"nor a gain >= 0")
        if self.controller == "ztorque":
            check_range("TopDriveParams.tau_f", self.tau_f, self.dt)   # explicit filter

    def gains(self) -> tuple[float, float]:
        """(kp, ki): the given values, a gain left at -1 from the controller's rule
        (:mod:`drillcosim.fmus.rig.tuning`)."""
        if self.controller == "softtorque":
            rule = softtorque_gains(self.Z, self.J_td, self.omega_s)
        else:   # stiff, and the inner loop of ztorque
            rule = stiff_gains(self.Z, self.J_td)
        return (rule[0] if self.kp == DERIVE else self.kp,
                rule[1] if self.ki == DERIVE else self.ki)


@dataclass(frozen=True)
class DrawworksParams(Validated):
    """The auto-driller: the hook-load H_0 that holds a weight-on-bit set-point ("wob") or a
    PI on the hook speed towards a rate of penetration ("rop"), within [H_min, H_max]."""

    mode: str = param("wob", "-", "chosen: weight on bit, the usual auto-driller mode",
                      choices=MODES)
    W_string: float = param(_W_G, "N", "Table B.3: chapter-5 BHA weight (M_hp + M_b) g = 206.7 kN; "
                            "the static balance W_b = W_g - H_0 (Appendix C.1, C.7 at V_0 = 0)",
                            lo=0.0, lo_open=True, hi=1e8, bounds="chosen: 10^4 t of string")
    kp: float = param(0.0, "N s/m", "chosen: integral action alone (the bit law is static "
                      "in V_0, C.7)", lo=0.0, hi=1e12, bounds="chosen: 10^5 times C.7's slope")
    ki: float = param(1e6, "N/m", "chosen: closed-loop time constant D / ki = 8 s with "
                      "D = 2 pi K_a / Omega_0 = 8e6 N s/m of the chapter-5 nominal point (C.7), "
                      "slower than the axial waves", lo=0.0, hi=1e12,
                      bounds="chosen: 10^6 times the default")
    H_min: float = param(0.0, "N", "chosen: the hook cannot push", lo=0.0, hi=1e8,
                         bounds="chosen: as W_string")
    H_max: float = param(_W_G, "N", "chosen: the whole string's weight (bit off bottom)",
                         lo=0.0, lo_open=True, hi=1e8, bounds="chosen: as W_string")
    H_init: float = param(_H_0, "N", "Sec. 5.4: nominal hook-load 56.6 kN (rop: the PI's start)",
                          lo=0.0, hi=1e8, bounds="chosen: as W_string")
    dt: float = param(1e-3, "s", "chosen: the pipe's PDE step (DrillPipeParams.dt)",
                      lo=1e-6, hi=1.0, bounds="chosen: as the pipe's step")

    def _check(self):
        check_range("DrawworksParams.H_max", self.H_max, self.H_min, lo_open=True)

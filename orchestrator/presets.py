"""Named parameter sets of chapters 2-5, as reconstructed in docs/parameters.md.

Each preset returns a :class:`SystemParams`; vary it with ``dataclasses.replace``.
Values not printed in the thesis are marked "chosen" at their definition, with the reason.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from drillcosim.fmus.bha_ast.params import BHAParams
from drillcosim.fmus.bha_ast.stabilizer_params import StabilizerParams
from drillcosim.fmus.bitrock.params import BitParams, BitRockParams, RockLayer
from drillcosim.fmus.bitrock.transport import n_theta_courant_one
from drillcosim.fmus.common.validation import check_choice, check_range
from drillcosim.fmus.drillpipe.lumped_params import LumpedPipeParams
from drillcosim.fmus.drillpipe.params import DrillPipeParams, RigInputs
from drillcosim.fmus.drillpipe.survey import build_and_hold, survey_json

RPM = 2.0 * math.pi / 60.0  # rad/s per rpm

# Table B.3 masses and inertias: M = rho pi (ro^2 - ri^2) L, I = rho L pi/2 (ro^4 - ri^4).
_RHO = 8000.0
_M_P = _RHO * math.pi * (0.067 ** 2 - 0.056 ** 2) * 1500.0       # 5.101e4 kg
_M_HP = _RHO * math.pi * (0.083 ** 2 - 0.038 ** 2) * 113.1       # 1.548e4 kg
_M_B = _RHO * math.pi * (0.083 ** 2 - 0.038 ** 2) * 40.9         # 5.597e3 kg
_I_HP = _RHO * 113.1 * math.pi / 2 * (0.083 ** 4 - 0.038 ** 4)   # 64.49 kg m2
_I_B = _RHO * 40.9 * math.pi / 2 * (0.083 ** 4 - 0.038 ** 4)     # 23.32 kg m2
# Lumped chapters 2 and 4: I_tot is not printed; iota = I_a / I_tot = 0.86 (Tables 2.1, B.1)
# with I_b above gives I_tot = I_b / (1 - iota) = 166.57 kg m2 (t* = 0.45 s as printed).
_IOTA = 0.86
_I_TOT = _I_B / (1.0 - _IOTA)


@dataclass(frozen=True)
class SystemParams:
    """One drilling system: pipe (distributed or lumped), BHA, bit-rock, rig inputs."""

    name: str
    pipe: DrillPipeParams | LumpedPipeParams
    bha: BHAParams
    bitrock: BitRockParams
    rig: RigInputs
    stabilizer: StabilizerParams = StabilizerParams()


def _lumped_bha(model: str) -> BHAParams:
    """Chapters 2 and 4: pipe mass and inertia lumped above the AST (Table 2.1 m*, iota)."""
    return BHAParams(model=model, M_a=_M_P + _M_HP, I_a=_I_TOT - _I_B, M_b=_M_B, I_b=_I_B)


def chapter2(model: str = "AST", W_0: float = 192e3, rpm: float = 80.0,
             Theta_deg: float = 0.0, Delta: float = 0.0) -> SystemParams:
    """Chapter 2 (deviated wells), Table 2.1 reproduced (docs/parameters.md, chapter 2).

    epsilon = sigma = 200 MPa (from L* and lambda of Table 2.1).  The chapter-2 laws
    (2.6, 2.12) carry no profile integrals: W_c = n a eps zeta d_n, so the bit is the
    flat profile (theta_zeta = xi = 1) and beta = mu xi zeta = 0.81 gives mu = 1.296.
    The operating point is the weight on bit W_0 = W_s - H_0 (Sec. 2.3.3: 192 kN, 80 rpm).
    """
    pipe = LumpedPipeParams()
    bit = BitParams(b=0.0, profile="flat")
    rock = RockLayer(epsilon=200e6, sigma=200e6, mu=0.81 / 0.625)
    return SystemParams(
        name="chapter2", pipe=pipe, bha=_lumped_bha(model),
        bitrock=BitRockParams(bit=bit, layers=(rock,), doc_model="delay"),
        rig=RigInputs(H_0=pipe.W_s - W_0, Omega_0=rpm * RPM),
        stabilizer=StabilizerParams(Theta=math.radians(Theta_deg), Delta=Delta))


def chapter3_layers() -> tuple[BitParams, RockLayer, RockLayer]:
    """Chapter 3, Table 3.1: bit (a = 10.8 cm, b = 22.2 cm) and the soft and hard layers.

    n, zeta, l_n are not printed for chapter 3: chosen as Table B.2 (the thesis's bit of
    chapters 2, 4, 5). Soft layer thickness 1 m: chosen, anything >= b.
    """
    bit = BitParams(n=6, zeta=0.625, l_n=1.2e-3, a=0.108, b=0.222, profile="parabolic")
    soft = RockLayer(epsilon=100e6, sigma=100e6, mu=0.5, thickness=1.0)
    hard = RockLayer(epsilon=200e6, sigma=200e6, mu=1.0)
    return bit, soft, hard


def chapter4(model: str = "AST", H_over_b: float = 1.0, H_0: float = 440e3, rpm: float = 80.0,
             n_layers: int = 40) -> SystemParams:
    """Chapter 4 (interbedded), Table 4.1 soft/hard layers alternating, thickness H = H_over_b * b.

    Bit height: Table 4.1 prints 22.2 cm, but Table B.1 (psi_bar, beta_nom) is only
    consistent with a_z = b/a ~ 0.2, i.e. b = 22.2 mm (docs/parameters.md, chapter 4): b = 0.0222 m here.
    """
    bit = BitParams(n=6, zeta=0.625, l_n=1.2e-3, a=0.108, b=0.0222, profile="parabolic")
    H = H_over_b * bit.b
    soft = RockLayer(epsilon=150e6, sigma=150e6, mu=0.75, thickness=H)
    hard = RockLayer(epsilon=200e6, sigma=200e6, mu=1.0, thickness=H)
    layers = [soft if k % 2 == 0 else hard for k in range(n_layers)]
    layers[-1] = replace(layers[-1], thickness=math.inf)  # the last layer is unbounded
    return SystemParams(
        name="chapter4", pipe=LumpedPipeParams(), bha=_lumped_bha(model),
        bitrock=BitRockParams(bit=bit, layers=tuple(layers), doc_model="delay"),
        rig=RigInputs(H_0=H_0, Omega_0=rpm * RPM))


def _n_theta(Omega_0: float, n: int, dt: float, courant: float) -> int:
    """Cut-surface cells for a steady Courant number ~ ``courant`` (1: exactly the largest
    count with C <= 1, transport.n_theta_courant_one)."""
    n_1 = n_theta_courant_one(Omega_0, n, dt)
    return n_1 if courant == 1.0 else max(2, round(courant * n_1))


CALIBRATIONS = {"statements": dict(k_a=1.0, k_t=1.0, mu=0.84)}
"""Chapter-5 values of k_a, k_t [1/s] and mu [-] other than the defaults: "statements" is
the best Courant-1 candidate of the calibration against the chapter's statements
(drillcosim.studies.calibration; README, "Chapter 5 against the thesis's statements"):
5 statements hold where the defaults hold 3, the two more both about the AST (the
contact-force reduction of Fig. 5.9, the peak bit speed of Fig. 5.7)."""


def chapter5(model: str = "AST", L: float = 1000.0, rock: float = 120e6, H_0: float = 56.6e3,
             rpm: float = 60.0, inclination_deg: float | None = None,
             interbedded: bool = False, courant: float = 1.0,
             calibration: str | None = None) -> SystemParams:
    """Chapter 5 (distributed): Table B.3 pipe and BHA (M_a = M_hp, I_a = I_hp), rock eps = sigma.

    Nominal point (Sec. 5.4): L = 1000 m (chosen among {700, 1000, 1500}), H_0 = 56.6 kN,
    60 rpm, eps = sigma = 120 MPa.  Bit: Table B.2 with b = 22.2 mm as in chapter 4
    (chosen: chapter 5 prints no bit height).  k_a, k_t, mu: not printed (see the
    DrillPipeParams and RockLayer defaults: calibrated, bench/calibrate_chapter5.py).
    The cut surface gets the largest cell count with Courant number <= 1 at this speed
    (transport.n_theta_courant_one), so each operating point transports with C ~ 1.
    ``courant`` < 1 scales that count down (N = max(2, round(courant N_1))): the steady
    transport then runs at Courant number ~ ``courant`` at every speed, with the numerical
    diffusion of the upwind scheme (5.44); Algorithm 5.1 gives the scheme, not the grid.

    Beyond the thesis: ``inclination_deg`` puts the pipe on a build-and-hold path to that
    inclination (:func:`deviated_path`; the pipe then carries its weight and wall friction,
    drillpipe.deviation) with the stabilizer's Theta the same (chapter 2's BHA friction;
    it acts with the lumped BHA, ``system_description(..., bha="lumped")``);
    ``interbedded`` replaces the rock by the chapter-4 formation (:func:`interbedded_layers`).
    ``calibration``: None (the defaults) or a key of :data:`CALIBRATIONS` (its k_a, k_t and
    the mu of the uniform rock; the interbedded formation keeps Table 4.1's mu).
    """
    check_range("courant", courant, 0.0, 1.0, lo_open=True)
    bit = BitParams(n=6, zeta=0.625, l_n=1.2e-3, a=0.108, b=0.0222, profile="parabolic")
    layers = interbedded_layers(bit.b) if interbedded else (RockLayer(epsilon=rock, sigma=rock),)
    pipe = DrillPipeParams(L=L)
    if calibration is not None:
        c = CALIBRATIONS[check_choice("calibration", calibration, tuple(CALIBRATIONS))]
        pipe = replace(pipe, k_a=c["k_a"], k_t=c["k_t"])
        if not interbedded:
            layers = (replace(layers[0], mu=c["mu"]),)
    stabilizer = StabilizerParams()
    if inclination_deg is not None:
        pipe = replace(pipe, survey=survey_json(deviated_path(L, inclination_deg)))
        stabilizer = replace(stabilizer, Theta=math.radians(inclination_deg))
    Omega_0 = rpm * RPM
    return SystemParams(
        name="chapter5", pipe=pipe,
        bha=BHAParams(model=model, M_a=_M_HP, I_a=_I_HP, M_b=_M_B, I_b=_I_B),
        bitrock=BitRockParams(bit=bit, layers=layers, doc_model="transport",
                              n_theta=_n_theta(Omega_0, bit.n, pipe.dt, courant)),
        rig=RigInputs(H_0=H_0, Omega_0=Omega_0), stabilizer=stabilizer)


KICK_OFF = 100.0
"""Kick-off depth of :func:`deviated_path` [m] (chosen: below the conductor, and high
enough that 90 deg is reached above the shortest chapter-5 pipe, 700 m)."""
BUILD_RATE = math.radians(6.0) / 30.0
"""Build rate of :func:`deviated_path` [rad/m] (chosen: 6 deg / 30 m, a medium-radius
build: 90 deg in 450 m)."""


def deviated_path(L: float, inclination_deg: float):
    """Build-and-hold survey: vertical to KICK_OFF, build at BUILD_RATE to inclination_deg,
    hold to L (0 deg: a vertical survey)."""
    return build_and_hold(L, KICK_OFF, BUILD_RATE, inclination_deg, field="inclination_deg")


def interbedded_layers(b: float, n_layers: int = 60) -> tuple:
    """Table 4.1's soft (150 MPa, mu 0.75) and hard (200 MPa, mu 1.0) layers alternating in
    beds of H = b (H / b = 1, the thinnest of Figs. 4.12-4.15), the last unbounded; 60 beds
    (chosen: 1.3 m, more than 80 s drill at the chapter-5 ROPs of about 1 cm/s)."""
    soft = RockLayer(epsilon=150e6, sigma=150e6, mu=0.75, thickness=b)
    hard = RockLayer(epsilon=200e6, sigma=200e6, mu=1.0, thickness=b)
    layers = [soft if k % 2 == 0 else hard for k in range(n_layers)]
    layers[-1] = replace(layers[-1], thickness=math.inf)
    return tuple(layers)


PRESETS = {"chapter2": chapter2, "chapter4": chapter4, "chapter5": chapter5}

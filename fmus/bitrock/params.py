"""Parameters of the bit-rock component: bit geometry, rock layers, depth-of-cut model."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..common.validation import ParameterError, Validated, param

PROFILES = ("parabolic", "linear", "flat")


@dataclass(frozen=True)
class BitParams(Validated):
    """PDC bit with n blades and profile z = f(r) (eqs. 3.2, 4.1); r = R/a, z = Z/a.

    ``profile``: "parabolic" f = a_z r^2, "linear" f = a_z r (a_z = b/a, Sec. 3.5.2.1),
    or "flat" (b = 0, f = 0: theta_zeta = xi = 1, the profile-free laws 2.6/2.12 of
    chapter 2).  A user profile is built with :mod:`drillcosim.fmus.bitrock.profile`.
    """

    n: int = param(6, "-", "Table B.2", lo=1, hi=30,
                   bounds="chosen: PDC bits have 3 to 12 blades")
    zeta: float = param(0.625, "-", "Table B.2 (cutting-face orientation)", lo=0.0, lo_open=True, hi=5.0,
                        bounds="chosen: Table B.2 gives 0.625; the cutting-force ratio is of order one")
    l_n: float = param(1.2e-3, "m", "Table B.2 (wear-flat length per blade)", lo=0.0, hi=0.05,
                       bounds="chosen: a wear flat longer than 5 cm is no blade")
    a: float = param(0.108, "m", "Tables 3.1/4.1 (bit radius)", lo=0.0, lo_open=True, hi=0.5,
                     bounds="chosen: bits of at most 1 m diameter")
    b: float = param(0.222, "m", "Table 3.1 (bit height)", lo=0.0, hi=1.0,
                     bounds="chosen: at most 1 m high")
    profile: str = param("parabolic", "-", "Sec. 3.5 (parabolic), 3.5.2.1 (linear)", choices=PROFILES)

    def _check(self):
        if self.profile == "flat" and self.b != 0.0:
            raise ParameterError(f"BitParams.b = {self.b!r} must be 0 for the flat profile")
        if self.profile != "flat" and self.b <= 0.0:
            raise ParameterError(f"BitParams.b = {self.b!r} is outside the allowed range (0, inf) "
                                 f"for the {self.profile} profile")

    @property
    def a_z(self) -> float:
        """Profile coefficient a_z = b/a (Sec. 3.5, 4.2.1.1)."""
        return self.b / self.a


@dataclass(frozen=True)
class RockLayer(Validated):
    """One rock layer: intrinsic specific energy, contact pressure, friction, thickness."""

    epsilon: float = param(120e6, "Pa", "Sec. 5.4 nominal (epsilon = sigma = 120 MPa)", lo=1e6, hi=1e10,
                           bounds="chosen: intrinsic specific energies of rocks, from soft shale to the hardest granite, lie well inside 1 MPa to 10 GPa")
    sigma: float = param(120e6, "Pa", "Sec. 5.4 nominal (epsilon = sigma = 120 MPa)", lo=1e6, hi=1e10,
                         bounds="chosen: contact pressures of rocks lie well inside 1 MPa to 10 GPa")
    mu: float = param(1.0, "-", "calibrated for chapter 5 (not printed): see "
                      "drillcosim.fmus.drillpipe.params and bench/calibrate_chapter5.py", lo=0.0, hi=5.0,
                      bounds="chosen: rock friction coefficients are below about 1.5")
    thickness: float = param(math.inf, "m", "chosen: unbounded (homogeneous rock)", lo=0.0,
                             lo_open=True, allow_inf=True)


DOC_MODELS = ("transport", "delay")


@dataclass(frozen=True)
class BitRockParams(Validated):
    """The bit-rock component: bit, ordered rock layers (top first), depth-of-cut model.

    ``doc_model``: "transport" = cut-surface PDE (5.13-5.16), "delay" = state-dependent
    delay (2.7-2.8, 4.5-4.6).
    """

    bit: BitParams = BitParams()
    layers: tuple = (RockLayer(),)
    doc_model: str = param("transport", "-", "chapter 5 (transport PDE)", choices=DOC_MODELS)
    n_theta: int = param(166, "-", "chosen: largest N with Courant <= 1 at 60 rpm, n = 6, dt = 1 ms "
                         "(C = 0.996); see transport.n_theta_courant_one", lo=2, hi=1000000,
                         bounds="chosen: bounds the cut-surface grid's memory (8 MB)")

    def _check(self):
        if len(self.layers) == 0:
            raise ParameterError("BitRockParams.layers = () is empty; give at least one RockLayer")
        for k, layer in enumerate(self.layers):
            if not isinstance(layer, RockLayer):
                raise ParameterError(f"BitRockParams.layers[{k}] = {layer!r} is not a RockLayer")
            if layer.thickness < self.bit.b:
                raise ParameterError(
                    f"BitRockParams.layers[{k}].thickness = {layer.thickness!r} m is thinner than "
                    f"the bit height b = {self.bit.b!r} m; allowed range [{self.bit.b:g}, inf] "
                    f"(eq. 4.8 assumes H >= b)")

"""Layered formation: which layers the bit engages at position U_b (Sec. 4.2.1.2-4.2.1.4).

Layers are ordered top first and numbered k = 1..K as in the thesis; layer k lies between
the interfaces L_{k-1} and L_k = L_{k-1} + H_k, with L_0 = 0 (depths positive downward).
U_b is the depth of the bit's lowest point.

Convention (eq. 4.8, read with k* the *largest* k such that U_b >= L_{k-1}; the text says
"minimum", which would always give k* = 1):

- the reported layer index k* is the layer holding the bit's lowest point:
  L_{k*-1} <= U_b < L_{k*};
- the engagement Z_b = min(b, U_b - L_{k*-1}) is how far the bit has entered layer k*;
  while Z_b < b the upper part of the bit is still in layer k*-1 (the transition of
  chapter 3 with upper = k*-1, lower = k*); Z_b = b means the bit is wholly in layer k*;
- layer 1 extends upward without bound and the last layer downward: above L_1 the bit is
  wholly in layer 1 (Z_b = b; the thesis starts its runs "fully engaged in the first
  layer", Algorithm B.1 and Sec. B.2), and below L_K it stays in layer K.

Every layer must be at least as thick as the bit (H_k >= b), so that the bit engages at
most two layers (Sec. 4.2.1.2).  :meth:`Formation.arrays` gives the njit form, one 2-D
array ``rows`` (rows ROW_L .. ROW_MU); :func:`layer_state` and :func:`formation_law` are
the per-step kernels.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from numba import njit

from .laws import (BIT_A, BIT_B, BIT_L_N, BIT_N, BIT_XI, BIT_ZETA_STAR, bit_constants,
                   transition_law)
from .params import BitParams, BitRockParams, RockLayer
from .profile import Profile, engaged_fractions, profile_for, search_right
from ..common.validation import ParameterError, Validated, check_range, param


ROW_L, ROW_EPS, ROW_SIGMA, ROW_MU = range(4)
"""Rows of the njit form of a formation (:meth:`Formation.arrays`), one (4, K+1) float
array: the interfaces L_0 .. L_K, then per layer k = 1..K (column k - 1) eps, sigma, mu;
the property rows' last column is NaN (no layer below L_K)."""


@dataclass(frozen=True)
class Formation(Validated):
    """Ordered rock layers (top first) drilled by a bit of height b (Sec. 4.2.1.2)."""

    layers: tuple = (RockLayer(),)
    b: float = param(0.222, "m", "Table 3.1 (bit height), checks H_k >= b", lo=0.0)

    def _check(self):
        if len(self.layers) == 0:
            raise ParameterError("Formation.layers = () is empty; give at least one RockLayer")
        for k, layer in enumerate(self.layers):
            if not isinstance(layer, RockLayer):
                raise ParameterError(f"Formation.layers[{k}] = {layer!r} is not a RockLayer")
            if layer.thickness < self.b:
                raise ParameterError(
                    f"Formation.layers[{k}].thickness = {layer.thickness!r} m is thinner than "
                    f"the bit height b = {self.b!r} m; allowed range [{self.b:g}, inf] "
                    f"(eq. 4.8 assumes H >= b)")

    @classmethod
    def from_params(cls, p: BitRockParams) -> "Formation":
        """The formation of a bit-rock parameter set."""
        return cls(layers=tuple(p.layers), b=p.bit.b)

    @classmethod
    def alternating(cls, first: RockLayer, second: RockLayer, thickness: float, count: int,
                    b: float) -> "Formation":
        """``count`` layers of equal ``thickness`` H, alternating first/second (Sec. 4.2.1.2);
        the last one is unbounded."""
        count = int(check_range("count", count, 1))
        layers = [replace(first if k % 2 == 0 else second, thickness=thickness)
                  for k in range(count)]
        layers[-1] = replace(layers[-1], thickness=math.inf)
        return cls(layers=tuple(layers), b=b)

    @property
    def interfaces(self) -> np.ndarray:
        """Interface depths L_0 = 0, L_k = L_{k-1} + H_k (K+1 entries; L_K may be inf)."""
        return np.concatenate(([0.0], np.cumsum([layer.thickness for layer in self.layers])))

    def arrays(self) -> np.ndarray:
        """The rows ROW_L .. ROW_MU for the njit kernels."""
        rows = np.full((4, len(self.layers) + 1), np.nan)
        rows[ROW_L] = self.interfaces
        for r, name in ((ROW_EPS, "epsilon"), (ROW_SIGMA, "sigma"), (ROW_MU, "mu")):
            rows[r, :-1] = [getattr(x, name) for x in self.layers]
        return rows

    def state(self, U_b: float, bit: BitParams, profile: Profile | None = None) -> "LayerState":
        """Layers and engagement at bit position U_b (convenience over :func:`layer_state`)."""
        if bit.b != self.b:
            raise ParameterError(f"BitParams.b = {bit.b!r} m differs from Formation.b = "
                                 f"{self.b!r} m")
        U_b = check_range("U_b", U_b)
        profile = profile_for(bit) if profile is None else profile
        bit_constants(bit, profile)  # checks that the profile's height is b/a
        return LayerState(*layer_state(U_b, self.arrays(), bit.b, bit.a, profile.table()))


class LayerState(NamedTuple):
    """What :func:`layer_state` returns: index k* (1-based), Z_b [m], q and the engaged
    fractions, and (eps, sigma, mu) of the upper and the lower layer."""

    k_star: int
    Z_b: float
    q: float
    thz_l: float
    thx_l: float
    eps_u: float
    sigma_u: float
    mu_u: float
    eps_l: float
    sigma_l: float
    mu_l: float


@njit(cache=True, inline="always")
def locate(U_b, rows, b):
    """Layer index k* (1-based) and engagement Z_b = min(b, U_b - L_{k*-1}), eq. (4.8).

    rows: the formation's (ROW_L holds the K+1 interfaces); in layer 1 (and above it)
    Z_b = b (see the module doc).
    """
    K = rows.shape[1] - 1
    k = search_right(rows, ROW_L, U_b)
    k = max(1, min(K, k))
    if k == 1:
        return 1, b
    return k, min(b, U_b - rows[ROW_L, k - 1])


@njit(cache=True, inline="always")
def layer_state(U_b, rows, b, a, tab):
    """Layers engaged at position U_b and the engagement radius q = f^{-1}(Z_b / a).

    Eqs. (4.8), (4.2)-(4.4), (4.12), (4.18), for the formation's rows (ROW_L .. ROW_MU),
    the bit height b and radius a and the profile table ``tab``
    (:meth:`~drillcosim.fmus.bitrock.profile.Profile.table`).  Upper layer k*-1 and lower
    layer k*; in layer 1 both are layer 1.  Returns the fields of :class:`LayerState`.
    """
    k, Z_b = locate(U_b, rows, b)
    q, thz, thx = engaged_fractions(Z_b / a, tab)
    lo = k - 1
    up = max(0, k - 2)
    return (k, Z_b, q, thz, thx, rows[ROW_EPS, up], rows[ROW_SIGMA, up], rows[ROW_MU, up],
            rows[ROW_EPS, lo], rows[ROW_SIGMA, lo], rows[ROW_MU, lo])


@njit(cache=True, inline="always")
def formation_law(U_b, d, rows, c, tab):
    """Interface law at bit position U_b and depth of cut d in a layered formation.

    Arguments: U_b, d, the formation's ``rows`` (:meth:`Formation.arrays`), the bit's
    constants ``c`` (:func:`~drillcosim.fmus.bitrock.laws.bit_array`, layout BIT_B ..)
    and the profile table ``tab`` (:meth:`~drillcosim.fmus.bitrock.profile.Profile.table`).

    :func:`layer_state` (4.8) then :func:`~drillcosim.fmus.bitrock.laws.transition_law` (4.9-4.20).
    Returns (W_c, T_c, W_f_max, beta, k*, Z_b).

    This chain is inlined into its callers (``inline="always"``): a numba call with
    array arguments reference-counts each array, which cost more than the law itself (with
    the inlining, the monolithic chapter-5 solver of bench/bench_chapter5.py went from
    ~1500x to ~2100x real time).
    """
    k, Z_b, q, thz, thx, eps_u, sigma_u, mu_u, eps_l, sigma_l, mu_l = layer_state(
        U_b, rows, c[BIT_B], c[BIT_A], tab)
    W_c, T_c, W_f_max, beta = transition_law(
        d, q, thz, thx, (c[BIT_A], c[BIT_N], c[BIT_L_N], c[BIT_ZETA_STAR], c[BIT_XI]),
        (eps_u, sigma_u, mu_u), (eps_l, sigma_l, mu_l))
    return W_c, T_c, W_f_max, beta, k, Z_b

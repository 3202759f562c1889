"""Bit profile z = f(r) and its integrals (eqs. 3.2, 3.6, 3.11, 3.13, 3.19, 3.21 / 4.1-4.18).

A profile maps the scaled radius r = R/a in [0, 1] to the scaled height z = Z/a, with
f(0) = 0 at the bit's lowest point and f increasing (Sec. 3.2.3).  It gives

- the bit-design integrals theta_zeta (3.11) and xi (3.19),
- the engaged fractions theta_zeta^l(q) (3.13) and theta_xi^l(q) (3.21) of the part
  r in [0, q] that is in the lower layer (the upper fractions are 1 - lower),
- the engagement radius q = f^{-1}(u) (3.6) for the engagement u = U/a in [0, f(1)].

Parabolic and linear profiles use closed forms; any other increasing profile (a callable
with its derivative, or sampled points) uses adaptive quadrature (scipy ``quad_vec``)
and bisection.  For njit dynamic kernels, :meth:`Profile.table` tabulates the engaged
fractions on a uniform grid in q and :func:`engaged_fractions` interpolates it.
"""
from __future__ import annotations

import math
from functools import cached_property
from typing import Callable

import numpy as np
from numba import njit
from scipy.integrate import quad_vec
from scipy.interpolate import PchipInterpolator

from ..common.validation import ParameterError, check_range

# Relative accuracy of the adaptive quadrature: well below the 1e-10 agreement the
# tests ask of it, well above round-off so that quad_vec terminates.
_QUAD_EPSREL = 1e-12
# Bisection halves [0, 1] this many times: 2^-60 < 1e-18, below double round-off of q.
_BISECTION_STEPS = 60
# Grid points of a profile table: the chord interpolation error of q = f^{-1}(u) is
# about h/4 = 6e-5 in the first cell of a parabola (q ~ sqrt(u)), O(h^2) elsewhere.
TABLE_POINTS = 4097


def check_array_range(name: str, x, lo: float, hi: float) -> np.ndarray:
    """``x`` as a float array if every entry lies in [lo, hi], else ParameterError
    naming ``name``, the first offending value and the range."""
    arr = np.asarray(x, dtype=float)
    bad = ~((arr >= lo) & (arr <= hi))
    if np.any(bad):
        check_range(name, float(arr[bad].flat[0]), lo, hi)
    return arr


TAB_U, TAB_THZ, TAB_THX = range(3)
"""Rows of a profile table (:meth:`Profile.table`), one 2-D float array (3, N): the
engagement u = f(q_i) and the engaged fractions theta_zeta^l(q_i), theta_xi^l(q_i) on the
uniform grid q_i = i/(N-1), as the njit kernels take it (:func:`engaged_fractions`)."""


class Profile:
    """An increasing bit profile z = f(r) on r in [0, 1] with f(0) = 0 (eq. 3.2).

    Subclasses give ``f`` and ``df`` (vectorized over numpy arrays); the integrals and
    the inverse default to quadrature and bisection, closed forms override them.
    """

    name = "profile"
    breakpoints = np.zeros(0)  # radii where f' is not smooth (knots of a sampled profile)

    def f(self, r):
        """Profile z = f(r), eq. (3.2) / (4.1)."""
        raise NotImplementedError

    def df(self, r):
        """Slope f'(r) = tan(alpha), eq. (3.4)."""
        raise NotImplementedError

    @cached_property
    def u_max(self) -> float:
        """Largest engagement u = f(1) = b/a, eq. (3.5)."""
        return float(self.f(1.0))

    def int_zeta(self, q):
        """int_0^q cos(alpha) dr = int_0^q (f'^2 + 1)^(-1/2) dr, eqs. (3.11), (3.13)."""
        return quad_int_zeta(self, q)

    def int_xi(self, q):
        """2 int_0^q r sec(alpha) dr = 2 int_0^q r (f'^2 + 1)^(1/2) dr, eqs. (3.19), (3.21)."""
        return quad_int_xi(self, q)

    @cached_property
    def theta_zeta(self) -> float:
        """Cutting-force orientation integral theta_zeta, eq. (3.11) / (4.11) / (5.12)."""
        return float(self.int_zeta(1.0))

    @cached_property
    def xi(self) -> float:
        """Wear-flat orientation integral xi, eq. (3.19) / (4.17) / (5.10)."""
        return float(self.int_xi(1.0))

    def theta_zeta_l(self, q):
        """Lower-layer cutting fraction theta_zeta^l(q), eq. (3.13) / (4.12)."""
        q = check_array_range("q", q, 0.0, 1.0)
        return self.int_zeta(q) / self.theta_zeta

    def theta_zeta_u(self, q):
        """Upper-layer cutting fraction theta_zeta^u(q) = 1 - theta_zeta^l(q), eq. (3.13)."""
        return 1.0 - self.theta_zeta_l(q)

    def theta_xi_l(self, q):
        """Lower-layer wear-flat fraction theta_xi^l(q), eq. (3.21) / (4.18)."""
        q = check_array_range("q", q, 0.0, 1.0)
        return self.int_xi(q) / self.xi

    def theta_xi_u(self, q):
        """Upper-layer wear-flat fraction theta_xi^u(q) = 1 - theta_xi^l(q), eq. (3.21)."""
        return 1.0 - self.theta_xi_l(q)

    def q_of_u(self, u):
        """Engagement radius q = f^{-1}(u), eq. (3.6) / (4.4), for u in [0, f(1)]."""
        u = check_array_range("u", u, 0.0, self.u_max)
        return bisect_q_of_u(self, u)

    def table(self, n: int = TABLE_POINTS) -> np.ndarray:
        """Tabulate u = f(q), theta_zeta^l(q), theta_xi^l(q) on q_i = i/(n-1): the rows
        TAB_U, TAB_THZ, TAB_THX of one (3, n) array."""
        n = int(check_range("n", n, 2))
        q = np.linspace(0.0, 1.0, n)
        u_tab = np.asarray(self.f(q), dtype=float)
        u_tab[0], u_tab[-1] = 0.0, self.u_max
        thz = np.asarray(self.theta_zeta_l(q), dtype=float)
        thx = np.asarray(self.theta_xi_l(q), dtype=float)
        thz[0], thz[-1], thx[0], thx[-1] = 0.0, 1.0, 0.0, 1.0
        return np.stack((u_tab, thz, thx))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, u_max={self.u_max:g})"


def quad_int_zeta(profile: Profile, q):
    """int_0^q (f'(r)^2 + 1)^(-1/2) dr by adaptive quadrature, vectorized over q (3.11, 3.13)."""
    return _cumulative_quad(lambda r: 1.0 / np.sqrt(profile.df(r) ** 2 + 1.0),
                            profile.breakpoints, q)


def quad_int_xi(profile: Profile, q):
    """2 int_0^q r (f'(r)^2 + 1)^(1/2) dr by adaptive quadrature, vectorized over q (3.19, 3.21)."""
    return _cumulative_quad(lambda r: 2.0 * r * np.sqrt(profile.df(r) ** 2 + 1.0),
                            profile.breakpoints, q)


def _cumulative_quad(g: Callable, breakpoints: np.ndarray, q):
    """int_0^q g(r) dr for every entry of q, g smooth between ``breakpoints``.

    The nodes {0} u breakpoints u q cut [0, max q] into segments on which g is smooth;
    one vector-valued adaptive integral (scipy ``quad_vec``) gives all segment integrals,
    whose cumulative sums are the answers.
    """
    q = np.asarray(q, dtype=float)
    nodes = np.unique(np.concatenate(([0.0], breakpoints, q.ravel())))
    nodes = nodes[nodes <= q.max(initial=0.0)]
    if nodes.size < 2:
        return np.zeros_like(q)
    lo, width = nodes[:-1], np.diff(nodes)
    seg, _ = quad_vec(lambda t: width * g(lo + width * t), 0.0, 1.0,
                      epsabs=0.0, epsrel=_QUAD_EPSREL)
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    return cum[np.searchsorted(nodes, q)]


def bisect_q_of_u(profile: Profile, u):
    """q = f^{-1}(u) by bisection on [0, 1], vectorized over u (eq. 3.6; f increasing)."""
    u = np.asarray(u, dtype=float)
    lo = np.zeros_like(u)
    hi = np.ones_like(u)
    for _ in range(_BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        below = np.asarray(profile.f(mid)) < u
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    return 0.5 * (lo + hi)


class ParabolicProfile(Profile):
    """Parabolic profile f = a_z r^2 (Sec. 3.5.1, 4.2.1.1, 5.2.2.1), closed forms."""

    name = "parabolic"

    def __init__(self, a_z: float):
        self.a_z = check_range("ParabolicProfile.a_z", a_z, 0.0, lo_open=True)

    def f(self, r):
        return self.a_z * np.asarray(r, dtype=float) ** 2

    def df(self, r):
        return 2.0 * self.a_z * np.asarray(r, dtype=float)

    def int_zeta(self, q):
        """asinh(2 a_z q) / (2 a_z); at q = 1 this is theta_zeta (3.11)."""
        return np.arcsinh(2.0 * self.a_z * np.asarray(q, dtype=float)) / (2.0 * self.a_z)

    def int_xi(self, q):
        """((1 + 4 a_z^2 q^2)^(3/2) - 1) / (6 a_z^2); at q = 1 this is xi (3.19).

        Written with expm1/log1p so that small a_z keeps its digits.
        """
        x = 4.0 * self.a_z ** 2 * np.asarray(q, dtype=float) ** 2
        return np.expm1(1.5 * np.log1p(x)) / (6.0 * self.a_z ** 2)

    def q_of_u(self, u):
        """q = sqrt(u / a_z), eq. (3.6)."""
        u = check_array_range("u", u, 0.0, self.u_max)
        return np.sqrt(u / self.a_z)


class LinearProfile(Profile):
    """Linear (conical) profile f = a_z r (Sec. 3.5.2.1), closed forms.

    cos(alpha) = (1 + a_z^2)^(-1/2) is constant, so theta_zeta^l(q) = q, theta_xi^l(q) = q^2.
    """

    name = "linear"

    def __init__(self, a_z: float):
        self.a_z = check_range("LinearProfile.a_z", a_z, 0.0, lo_open=True)

    def f(self, r):
        return self.a_z * np.asarray(r, dtype=float)

    def df(self, r):
        return np.full_like(np.asarray(r, dtype=float), self.a_z)

    def int_zeta(self, q):
        return np.asarray(q, dtype=float) / math.sqrt(1.0 + self.a_z ** 2)

    def int_xi(self, q):
        return math.sqrt(1.0 + self.a_z ** 2) * np.asarray(q, dtype=float) ** 2

    def q_of_u(self, u):
        """q = u / a_z, eq. (3.6)."""
        u = check_array_range("u", u, 0.0, self.u_max)
        return u / self.a_z


class FlatProfile(Profile):
    """Flat bit f = 0 (b = 0): theta_zeta = xi = 1, the profile-free laws of chapter 2.

    There is no transition phase: the only engagement is u = 0 = b/a, and a bit whose
    lowest point has reached a layer is wholly in it, so q_of_u(0) = 1.
    """

    name = "flat"

    def f(self, r):
        return np.zeros_like(np.asarray(r, dtype=float))

    def df(self, r):
        return np.zeros_like(np.asarray(r, dtype=float))

    def int_zeta(self, q):
        return np.asarray(q, dtype=float)

    def int_xi(self, q):
        return np.asarray(q, dtype=float) ** 2

    def q_of_u(self, u):
        u = check_array_range("u", u, 0.0, 0.0)
        return np.ones_like(u)


class UserProfile(Profile):
    """Any increasing profile given as f and its derivative df (vectorized callables).

    Checked on construction: f(0) = 0, and f'(r) > 0 on (0, 1] (f'(0) = 0 is allowed: a
    parabola-like apex), sampled on ``n_check`` points of [0, 1].  A re-entrant (nose)
    profile with f' <= 0 somewhere is not invertible (Sec. 3.2.3) and is rejected.
    """

    def __init__(self, f: Callable, df: Callable, name: str = "user", n_check: int = 2001):
        self._f, self._df, self.name = f, df, name
        f0 = float(f(np.zeros(1))[0])
        if f0 != 0.0:
            raise ParameterError(f"profile {name!r}: f(0) = {f0!r} must be 0 "
                                 f"(origin at the lowest point of the bit, Sec. 3.2.3)")
        r = np.linspace(0.0, 1.0, int(n_check))
        slope = np.asarray(df(r), dtype=float)
        bad = np.flatnonzero(~(slope > 0.0))
        bad = bad[~((bad == 0) & (slope[0] == 0.0))]
        if bad.size:
            i = bad[0]
            raise ParameterError(f"profile {name!r} is not increasing: f'(r) = {float(slope[i])!r} at "
                                 f"r = {r[i]:g}; allowed range of f' is (0, inf) on (0, 1] "
                                 f"(Sec. 3.2.3: f must be invertible)")

    @classmethod
    def from_samples(cls, r, z, name: str = "sampled") -> "UserProfile":
        """Monotone cubic (PCHIP) profile through points (r_i, z_i), r from 0 to 1, z_0 = 0."""
        r = np.asarray(r, dtype=float)
        z = np.asarray(z, dtype=float)
        if r.ndim != 1 or r.shape != z.shape or r.size < 2:
            raise ParameterError(f"profile {name!r}: r and z must be 1-D of equal length >= 2, "
                                 f"got shapes {r.shape} and {z.shape}")
        if r[0] != 0.0 or r[-1] != 1.0:
            raise ParameterError(f"profile {name!r}: samples must span r = 0 to 1, "
                                 f"got r from {float(r[0])!r} to {float(r[-1])!r}")
        if np.any(np.diff(r) <= 0.0):
            i = int(np.flatnonzero(np.diff(r) <= 0.0)[0]) + 1
            raise ParameterError(f"profile {name!r}: r must increase, r[{i}] = {float(r[i])!r} "
                                 f"after r[{i - 1}] = {float(r[i - 1])!r}")
        dz = np.diff(z)
        if np.any(~(dz > 0.0)):
            i = int(np.flatnonzero(~(dz > 0.0))[0]) + 1
            raise ParameterError(f"profile {name!r} is not increasing: z = {float(z[i])!r} at "
                                 f"r = {r[i]:g} after z = {float(z[i - 1])!r} at r = {r[i - 1]:g} "
                                 f"(Sec. 3.2.3: f must be invertible)")
        spline = PchipInterpolator(r, z)
        profile = cls(spline, spline.derivative(), name=name)
        profile.breakpoints = r[1:-1]
        return profile

    def f(self, r):
        return self._f(np.asarray(r, dtype=float))

    def df(self, r):
        return self._df(np.asarray(r, dtype=float))


def profile_for(bit) -> Profile:
    """The profile named by ``BitParams.profile`` with a_z = b/a (Sec. 3.5, 3.5.2.1)."""
    if bit.profile == "parabolic":
        return ParabolicProfile(bit.a_z)
    if bit.profile == "linear":
        return LinearProfile(bit.a_z)
    return FlatProfile()


def check_profile_height(profile: Profile, bit) -> None:
    """Raise ParameterError unless the profile's height f(1) equals b/a of ``bit``.

    Relative slack 1e-12: f(1) and b/a are computed by different roundings.
    """
    if abs(profile.u_max - bit.b / bit.a) > 1e-12 * max(1.0, bit.b / bit.a):
        raise ParameterError(f"BitParams.b = {bit.b!r} m does not match the profile "
                             f"{profile.name!r}: a f(1) = {bit.a * profile.u_max!r} m")


@njit(cache=True, inline="always")
def search_right(rows, r, x):
    """np.searchsorted(rows[r], x, side="right") on row r of a 2-D array with its rows
    sorted and free of NaN: the number of entries <= x (NaN x sorts last, as in numpy).
    A bisection over the row in place: taking the row out as an array (a view) would
    reference-count the table at every call."""
    lo, hi = 0, rows.shape[1]
    while lo < hi:
        mid = (lo + hi) // 2
        if x < rows[r, mid]:   # False for NaN x: it sorts last
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True, inline="always")
def engaged_fractions(u, tab):
    """q = f^{-1}(u) (3.6 / 4.4) and theta_zeta^l(q), theta_xi^l(q) (3.13, 3.21 / 4.12, 4.18).

    Linear interpolation in a profile table ``tab`` (rows TAB_U, TAB_THZ, TAB_THX of
    :meth:`Profile.table`: uniform grid q_i = i/(N-1), u increasing).  u >= f(1) gives the
    bit wholly in the lower layer (1, 1, 1), u <= 0 wholly in the upper layer (0, 0, 0).
    Returns (q, theta_zeta^l, theta_xi^l).
    """
    m = tab.shape[1] - 1
    if u >= tab[TAB_U, m]:
        return 1.0, 1.0, 1.0
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    i = search_right(tab, TAB_U, u) - 1
    w = (u - tab[TAB_U, i]) / (tab[TAB_U, i + 1] - tab[TAB_U, i])
    q = (i + w) / m
    thz = tab[TAB_THZ, i] + w * (tab[TAB_THZ, i + 1] - tab[TAB_THZ, i])
    thx = tab[TAB_THX, i] + w * (tab[TAB_THX, i + 1] - tab[TAB_THX, i])
    return q, thz, thx

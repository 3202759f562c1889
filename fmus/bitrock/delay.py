"""State-dependent delay of the depth of cut, eqs. (2.7)-(2.8) / (4.5)-(4.6).

The blade now at the bit's angle Phi_b(t) cuts the surface left by the previous blade,
which passed this angle t_n(t) ago:

    Phi_b(t) - Phi_b(t - t_n) = 2 pi / n,        d_n(t) = U_b(t) - U_b(t - t_n).

History.  A ring buffer holds samples (t_k, Phi_k, U_k) of the bit's motion, one per call,
linearly interpolated in between; the initial history is steady drilling,
Phi_b = phi_0 + Omega_0 (t - t_0), U_b = u_0 + V_0 (t - t_0) for t <= t_0, which two
samples at t_0 - 2 pi/(n Omega_0) and t_0 represent exactly.

Look-up in O(1) amortized.  A pointer j marks the last sample with Phi_j <= Phi_b(t) - 2 pi/n;
as that target never decreases, j only moves forward and each sample is passed once.
When several roots exist (the bit stood still at the target angle) the latest is taken:
the previous blade marked the surface last when it left that angle.

Torsional stick (Omega_b = 0): the target angle stays put, so does the root s = t - t_n,
and the delay grows like t; d_n = U_b(t) - U_b(s) follows the axial motion alone.  Inside a run of
equal angles only the first and the last sample can ever be a root or an interpolation
end, so the buffer keeps just these two: a stick of any duration costs no buffer.

Backward rotation (Omega_b < 0, excluded by the thesis): (2.8) then has several roots.
The look-up uses the furthest angle reached, Phi_hat(t) = max over s <= t of Phi_b(s),
in place of Phi_b: a backward excursion and its return are seen as a stick of the cut
front, and d_n keeps the value (2.7) of that stick.  The lag Phi_hat - Phi_b (the angle
the bit is behind its cut front) is reported so that the caller can tell.  The transport
model (transport.py) instead carries the surface back and cuts nothing while turning
backwards; for Omega_b >= 0 the two models are the same (2.7 solves 5.13 along its
characteristics).

A buffer too short for the current delay raises :class:`DelayHistoryTooShort`.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from ..common.validation import check_range


@numba.njit(cache=True)
def delay_init(t_0, phi_0, u_0, omega_0, v_0, blade_angle, ring_t, ring_phi, ring_u, idx, out):
    """Steady history for t <= t_0 (two exact samples of the linear motion), eqs. (2.8), (C.5).

    ``idx`` = [samples written, pointer j, pointer moves]; ``out`` = [t_n, d_n, lag].
    """
    t_n0 = blade_angle / omega_0
    ring_t[0] = t_0 - t_n0
    ring_phi[0] = phi_0 - blade_angle
    ring_u[0] = u_0 - v_0 * t_n0
    ring_t[1] = t_0
    ring_phi[1] = phi_0
    ring_u[1] = u_0
    idx[0] = 2
    idx[1] = 0
    idx[2] = 0
    out[0] = t_n0
    out[1] = v_0 * t_n0
    out[2] = 0.0


@numba.njit(cache=True)
def delay_step(t, phi_b, u_b, blade_angle, ring_t, ring_phi, ring_u, idx, out):
    """Store the bit's state at time t and solve (2.8) for t_n, then d_n by (2.7), in place.

    ``blade_angle`` = 2 pi / n.  Writes ``out`` = [t_n, d_n, Phi_hat - Phi_b] and updates
    ``idx`` = [samples written, pointer j, pointer moves].  Returns 0 on success;
    1 if the buffer is too short (the sample is not stored; the pointer has moved to
    the root's interval, so the needed length is idx[0] + 1 - idx[1] samples);
    2 if t is not after the last sample or an input is not finite (nothing is changed).
    """
    cap = ring_t.shape[0]
    count = idx[0]
    j = idx[1]
    newest = (count - 1) % cap
    if not (np.isfinite(t) and np.isfinite(phi_b) and np.isfinite(u_b) and t > ring_t[newest]):
        return 2
    phi_hat = max(phi_b, ring_phi[newest])
    target = phi_hat - blade_angle
    moves = 0
    while j + 1 < count and ring_phi[(j + 1) % cap] <= target:
        j += 1
        moves += 1
    idx[1] = j
    idx[2] += moves
    flat = ring_phi[newest] == phi_hat and ring_phi[(count - 2) % cap] == phi_hat
    if flat:
        slot = newest
    else:
        if j <= count - cap:
            return 1
        slot = count % cap
        count += 1
    ring_t[slot] = t
    ring_phi[slot] = phi_hat
    ring_u[slot] = u_b
    idx[0] = count
    k0 = j % cap
    k1 = (j + 1) % cap
    w = (target - ring_phi[k0]) / (ring_phi[k1] - ring_phi[k0])
    out[0] = t - (ring_t[k0] + w * (ring_t[k1] - ring_t[k0]))
    out[1] = u_b - (ring_u[k0] + w * (ring_u[k1] - ring_u[k0]))
    out[2] = phi_hat - phi_b
    return 0


class DelayHistoryTooShort(RuntimeError):
    """The ring buffer no longer holds the sample the delay t_n(t) needs."""


class DelayHistory:
    """Ring buffer of the bit's (t, Phi_b, U_b) and the delay look-up of (2.7)-(2.8).

    ``capacity``: samples kept.  It must exceed the longest delay outside stick in
    steps, (2 pi / n) / (Omega_b dt) at the slowest sustained rotation, plus two.
    Default 65536 (chosen: about 390 nominal delays at 60 rpm, n = 6, dt = 1 ms; 1.5 MB).
    """

    def __init__(self, n: int, omega_0: float, v_0: float, capacity: int = 65536,
                 t_0: float = 0.0, phi_0: float = 0.0, u_0: float = 0.0):
        check_range("DelayHistory.n", n, 1)
        check_range("DelayHistory.omega_0", omega_0, 0.0, lo_open=True)
        check_range("DelayHistory.v_0", v_0)
        check_range("DelayHistory.capacity", capacity, 3)
        for name, value in (("t_0", t_0), ("phi_0", phi_0), ("u_0", u_0)):
            check_range(f"DelayHistory.{name}", value)
        self.blade_angle = 2.0 * math.pi / n
        self.ring_t = np.empty(int(capacity))
        self.ring_phi = np.empty(int(capacity))
        self.ring_u = np.empty(int(capacity))
        self.idx = np.zeros(3, dtype=np.int64)
        self.out = np.empty(3)
        delay_init(t_0, phi_0, u_0, omega_0, v_0, self.blade_angle,
                   self.ring_t, self.ring_phi, self.ring_u, self.idx, self.out)

    @property
    def t_n(self) -> float:
        """Current delay t_n, eq. (2.8) [s]."""
        return float(self.out[0])

    @property
    def d_n(self) -> float:
        """Current depth of cut per blade, eq. (2.7) [m]."""
        return float(self.out[1])

    @property
    def lag(self) -> float:
        """Angle the bit is behind the furthest angle it reached (backward rotation) [rad]."""
        return float(self.out[2])

    @property
    def pointer_moves(self) -> int:
        """Total moves of the look-up pointer since the start (at most one per sample)."""
        return int(self.idx[2])

    def min_step(self) -> float:
        """The shortest step whose samples over the current delay t_n fit the buffer:
        t_n / (capacity - 2) (a delay of t_n / h samples plus the two that bracket it) [s]."""
        return self.t_n / (self.ring_t.shape[0] - 2)

    def step(self, t: float, phi_b: float, u_b: float) -> tuple[float, float]:
        """Record the bit's state at time t; return (t_n, d_n)."""
        status = delay_step(t, phi_b, u_b, self.blade_angle, self.ring_t, self.ring_phi,
                            self.ring_u, self.idx, self.out)
        if status == 1:
            raise self.too_short(t)
        if status == 2:
            raise ValueError(f"bit-rock delay: cannot record t = {t!r} s, Phi_b = {phi_b!r} rad, "
                             f"U_b = {u_b!r} m (need finite values and t after the last sample "
                             f"t = {self.ring_t[(int(self.idx[0]) - 1) % self.ring_t.shape[0]]!r} s)")
        return self.t_n, self.d_n

    # --- saved state (a part of the bit-rock's StateFields) --------------------------

    @property
    def structure(self) -> dict:
        return {"capacity": self.ring_t.shape[0]}

    def _live(self, idx) -> np.ndarray:
        """The sample numbers a later :func:`delay_step` can read with counters ``idx``: the
        look-up pointer j on (it never moves back) and sample count - 2 (the flat-run test),
        to the newest; at most one buffer length (older slots hold newer samples)."""
        count, j = int(idx[0]), int(idx[1])
        return np.arange(max(min(j, count - 2), count - self.ring_t.shape[0]), count)

    def save(self) -> dict:
        """The counters, the last look-up and the live samples (:meth:`_live`): all that
        later steps read, a few delays' worth instead of the whole buffer."""
        live = self._live(self.idx)
        return {"idx": self.idx.copy(), "out": self.out.copy(),
                **{k: np.take(ring, live, mode="wrap") for k, ring in self._rings()}}

    def restore(self, saved: dict) -> None:
        """Write a :meth:`save` back in place; ValueError (nothing changed) if it does not
        fit this buffer."""
        idx = saved["idx"]
        if not (isinstance(idx, np.ndarray) and idx.shape == (3,) and idx.dtype == np.int64
                and 2 <= idx[0] and 0 <= idx[1] < idx[0]):
            raise ValueError(f"delay history counters {idx!r} are not valid")
        live = self._live(idx)
        if np.shape(saved["out"]) != (3,):
            raise ValueError(f"delay history: last look-up of shape {np.shape(saved['out'])}")
        for k, _ in self._rings():
            if np.shape(saved[k]) != live.shape:
                raise ValueError(f"delay history: {np.shape(saved[k])} samples of {k}, the "
                                 f"counters {idx.tolist()} need {live.shape}")
        for k, ring in self._rings():
            np.put(ring, live, saved[k], mode="wrap")
        np.copyto(self.idx, idx)
        np.copyto(self.out, saved["out"])

    def _rings(self):
        return (("t", self.ring_t), ("phi", self.ring_phi), ("u", self.ring_u))

    def too_short(self, t: float) -> DelayHistoryTooShort:
        """The error for a sample at time t that :func:`delay_step` refused with status 1."""
        needed = int(self.idx[0]) + 1 - int(self.idx[1])
        return DelayHistoryTooShort(
            f"bit-rock delay: at t = {t!r} s the delay t_n needs {needed} stored samples "
            f"but the history holds {self.ring_t.shape[0]}; raise DelayHistory.capacity")

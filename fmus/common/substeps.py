"""Stepping helpers of the component adapters: sub-steps inside a macro step, warm-up.

A component steps its kernels with an internal step dt.  A communication (macro) step h
is split into m sub-steps with the inputs held (:func:`substep_split`):

- h = k dt (to WHOLE_RTOL): k steps of dt, the component's own scheme;
- any other h: m = ceil(h / dt) equal sub-steps h / m <= dt.  A sub-step is never longer
  than dt, so a Courant number that is at most 1 at dt (the pipe's upwind scheme, the
  cut-surface transport) stays at most 1; it is smaller, so the upwind schemes diffuse
  more (docs/architecture.md, "Communication steps", gives the measured cost).

The split is continuous from below at h = k dt (h -> k dt from below keeps m = k and the
sub-step tends to dt), not from above: there m = k + 1 sub-steps of k dt / (k + 1), a
different scheme, however close h is to k dt.
"""
from __future__ import annotations

import copy
import math

import numpy as np

from .validation import ParameterError, check_range

WHOLE_RTOL = 1e-9
"""A macro step within WHOLE_RTOL (relative) of k internal steps is taken as k steps of dt.
Chosen: masters send steps as differences of communication points, t_{n+1} - t_n, a few
ulp off k dt; 1e-9 is far above that and far below any step a user means as different."""

MIN_STEP_FRACTION = 1e-6
"""The shortest macro step a component takes, as a fraction of its internal step dt.
Chosen: a sub-step of 1e-6 dt still moves the pipe's waves and the cut surface by 1e-6
of a cell, so the round-off of the 1e6 sub-steps that carry a wave across one cell
(1e6 * 2^-53 = 1.1e-10 of the invariants) stays far below the schemes' first-order error;
and the FMU's time still resolves such a step: at dt = 1 ms it is 1 ns, 550 ulp of
t = 1e4 s (a run of almost three hours), so the check of the communication point
(TIME_RTOL of the step plus 8 ulp, drillcosim.fmus.common.fmi) and the bit-rock delay
history (samples at t + (k + 1/2) h, strictly ordered) keep working.  Shorter steps move
the state by amounts at the round-off of the grids and of the time."""


def substep_split(macro: float, internal: float) -> tuple[int, float]:
    """(m, sub-step) of a macro step h = ``macro`` > 0 (module doc): (k, dt) if
    h = k dt within WHOLE_RTOL, else (ceil(h / dt), h / m)."""
    m = round(macro / internal)
    if m >= 1 and abs(m * internal - macro) <= WHOLE_RTOL * macro:
        return m, internal
    m = math.ceil(macro / internal)
    return m, macro / m


class Substeps:
    """:func:`substep_split` of one component, remembering the last macro step (a master
    repeats the same macro step, so the split is computed once).  ``min_step`` is the
    shortest macro step it takes (MIN_STEP_FRACTION of dt)."""

    def __init__(self, component: str, internal: float):
        self.component, self.internal = component, internal
        self.min_step = MIN_STEP_FRACTION * internal
        self._macro, self._m, self._length = None, 0, internal

    def split(self, t: float, macro: float) -> tuple[int, float, str]:
        """(m, sub-step, "") for the macro step from t, or (0, 0.0, message) if it is
        shorter than ``min_step`` or not finite (the component then refuses the step;
        through the FMU, :meth:`drillcosim.fmus.common.fmi.SteppedSlave.do_step` has
        refused it before)."""
        if macro == self._macro:
            return self._m, self._length, ""
        if not self.min_step <= macro < math.inf:
            return 0, 0.0, (f"{self.component} at t = {t!r} s: macro step {macro!r} s is outside "
                            f"the allowed range [{self.min_step!r}, inf) s ({MIN_STEP_FRACTION:g} "
                            f"of its internal step dt = {self.internal!r} s and up)")
        self._m, self._length = substep_split(macro, self.internal)
        self._macro = macro
        return self._m, self._length, ""


def warm_up(component, dt: float, u: np.ndarray) -> None:
    """Compile the component's step kernels now (exitInitializationMode), not in the first
    doStep: take one step of length dt with the input vector ``u`` (the stepper contract
    of :mod:`drillcosim.fmus.common.fmi`) on a deep copy and drop the copy.

    An FMU extracted to a new folder has no numba cache, so the first call compiles;
    doing it here keeps compilation out of the stepping loop (and its timing).
    """
    copy.deepcopy(component).step(0.0, dt, u)


def whole_steps(name: str, duration: float, dt: float) -> int:
    """duration / dt as an integer, or a ParameterError if it is not a whole number of steps."""
    check_range(name, duration, 0.0, lo_open=True)
    n = round(duration / dt)
    if abs(n * dt - duration) > 1e-9 * max(duration, dt):
        raise ParameterError(f"{name} = {duration!r} s is not a whole number of steps "
                             f"dt = {dt!r} s; allowed values k * dt")
    return n

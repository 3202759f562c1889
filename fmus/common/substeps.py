"""Stepping helpers of the component adapters: sub-steps inside a macro step, warm-up."""
from __future__ import annotations

import copy

import numpy as np

from .validation import ParameterError, check_range


def substep_count(component: str, t: float, macro: float, internal: float) -> tuple[int, str]:
    """(m, "") with macro = m * internal, or (0, message) if the macro step is not a whole
    number of the component's internal steps (the component then refuses the step)."""
    m = round(macro / internal)
    if m < 1 or abs(m * internal - macro) > 1e-9 * macro:
        return 0, (f"{component} at t = {t!r} s: macro step {macro!r} s is not a whole number "
                   f"of its internal step dt = {internal!r} s; allowed: k * dt, k >= 1")
    return m, ""


class Substeps:
    """:func:`substep_count` of one component, remembering the last macro step (a master
    repeats the same macro step, so the count is computed once)."""

    def __init__(self, component: str, internal: float):
        self.component, self.internal = component, internal
        self._macro, self._m = None, 0

    def count(self, t: float, macro: float) -> tuple[int, str]:
        if macro == self._macro:
            return self._m, ""
        m, message = substep_count(self.component, t, macro, self.internal)
        if m:
            self._macro, self._m = macro, m
        return m, message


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

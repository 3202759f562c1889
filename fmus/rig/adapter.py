"""The stepper adapter both rig components share: a kernel over packed state and constants."""
from __future__ import annotations

import numpy as np

from ..common.state import StateFields
from ..common.substeps import Substeps, warm_up


class KernelComponent:
    """Stepper adapter over a rig kernel ``kernel(m, length, s, u, c, y)``: m sub-steps of
    one length (:meth:`Substeps.split`) with the inputs u held, the state s in place, the
    constants c, the outputs y.  A subclass sets ``kernel`` (a staticmethod) and calls
    :meth:`_start`."""

    kernel = None

    def _start(self, name: str, dt: float, facts: dict, u_warm: np.ndarray) -> None:
        """Saved state (s, and the facts a state must match), sub-steps and the kernel's
        compilation; ``s``, ``c`` and ``y`` must be set."""
        self.state_fields = StateFields(arrays={"s": self.s}, facts=facts)
        self.substeps = Substeps(name, dt)
        self.min_step = self.substeps.min_step
        warm_up(self, dt, u_warm)

    def step(self, t, h, u):
        m, length, message = self.substeps.split(t, h)
        if not m:
            return False, message
        self.kernel(m, length, self.s, u, self.c, self.y)
        return True, ""

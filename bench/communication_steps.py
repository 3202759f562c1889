"""Accuracy cost of communication steps that are not a whole number of PDE steps.

The undamped default pipe (L = 1000 m, dt = 1 ms: C_a = 1, C_t = 0.99898) carries a
smooth pulse sin^4 of 250 m in its downward invariant from 100-350 m towards the bottom,
with the end inputs held at rest, so the exact solution is the pulse translated by c t.
It is stepped as the DrillPipe FMU steps a macro step h (substep_split: k steps dt for
h = k dt, else m = ceil(h / dt) sub-steps of h / m at the Courant numbers C (h / m) / dt)
n = round(T / h) times, T = 0.105 s (whole for h = 0.7, 1, 1.5, 2.5 ms), and compared with
the exact solution at n h.  Printed: the largest error of each family's invariant over
the pipe, relative to the pulse amplitude.

h -> dt from below tends to the h = dt error; from above, h = dt (1 + eps) takes two
sub-steps at Courant numbers near 1/2, the most diffusive split.
Run: python3 bench/communication_steps.py   (a few seconds)
"""
from __future__ import annotations

import numpy as np

from drillcosim.fmus.common.substeps import substep_split
from drillcosim.fmus.drillpipe.grid import pipe_grid
from drillcosim.fmus.drillpipe.params import DrillPipeParams
from drillcosim.fmus.drillpipe.stepper import PipeStepper

PIPE = DrillPipeParams(k_a=0.0, k_t=0.0)
AMPLITUDE, START, WIDTH = 0.1, 100.0, 250.0   # m/s (rad/s), m, m
T = 0.105   # s: a whole number of steps 0.7, 1, 1.5 and 2.5 ms; both pulses stay inside
RATIOS = (1.0, 0.7, 1.5, 2.5, 1 - 1e-3, 1 + 1e-3, 1 - 1e-6, 1 + 1e-6)


def pulse(x):
    s = (np.asarray(x) - START) / WIDTH
    return np.where((s >= 0) & (s <= 1), AMPLITUDE * np.sin(np.pi * s) ** 4, 0.0)


def errors(ratio: float) -> tuple[float, float, int, float]:
    """(axial, torsional) largest relative error at the end, the sub-steps per macro step
    and their length."""
    g = pipe_grid(PIPE)
    a_a, a_t = pulse(g.x_a), pulse(g.x_t)   # alpha = f, beta = 0: V = f / 2, W = Z f / 2
    pipe = PipeStepper.from_state(PIPE, a_a / 2, PIPE.Z_a * a_a / 2, a_t / 2,
                                  PIPE.Z_t * a_t / 2, grid=g)
    h = ratio * g.dt
    n = round(T / h)
    m, length = substep_split(h, g.dt)
    u = np.zeros(4)   # V_L = Omega_L = 0 at the bottom, H_0 = Omega_0 = 0 at the top
    for _ in range(n):
        pipe.advance(u, m, length)
    t = n * h
    err_a = np.abs(pipe.alpha_a - pulse(g.x_a - PIPE.c_a * t)).max() / AMPLITUDE
    err_t = np.abs(pipe.alpha_t - pulse(g.x_t - PIPE.c_t * t)).max() / AMPLITUDE
    return err_a, err_t, m, length


def main() -> None:
    g = pipe_grid(PIPE)
    print(f"pipe L = {PIPE.L:g} m, dt = {g.dt:g} s, C_a = {g.C_a:.5f}, C_t = {g.C_t:.5f}; "
          f"pulse {WIDTH:g} m, errors relative to its amplitude")
    print(f"  {'h / dt':>10} {'sub-steps':>9} {'C_a':>8} {'C_t':>8} {'axial':>10} {'torsional':>10}")
    for ratio in RATIOS:
        err_a, err_t, m, length = errors(ratio)
        scale = length / g.dt
        print(f"  {ratio:10.7g} {m:9d} {g.C_a * scale:8.4f} {g.C_t * scale:8.4f} "
              f"{err_a:10.3e} {err_t:10.3e}")


if __name__ == "__main__":
    main()

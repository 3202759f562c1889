"""Calibration map of the unprinted chapter-5 values k_a = k_t and mu (docs/parameters.md, chapter 5).

For the nominal BM case (H_0 = 56.6 kN, 60 rpm, L = 1000 m, eps = sigma = 120 MPa) it
classifies the response over a grid of damping k_a = k_t and wear-flat friction mu:

- "stick-slip": axial stick-slip limit cycle (V_b = 0 on part of the cycle) without bit
  bounce, the response of Fig. 5.7;
- "bounce": the bit leaves the rock (d_n < 0), outside the laws' validity;
- "steady": the perturbation dies out.

The defaults (DrillPipeParams.k_a, k_t, RockLayer.mu) are taken inside the stick-slip
region.  Run: python3 bench/calibrate_chapter5.py  (about 10 s).
"""
from __future__ import annotations

import dataclasses as dc

import numpy as np

from drillcosim.solvers.chapter5 import initial_model, simulate
from drillcosim.presets import chapter5

T_END, WINDOW = 80.0, 40.0


def classify(k: float, mu: float, model: str = "BM") -> tuple[str, float, float]:
    s = chapter5(model=model)
    s = dc.replace(s, pipe=dc.replace(s.pipe, k_a=k, k_t=k),
                   bitrock=dc.replace(s.bitrock, layers=(dc.replace(s.bitrock.layers[0], mu=mu),)))
    m = initial_model(s)
    r = simulate(m, T_END, 0.001)
    w = r.time >= WINDOW
    V = r.values["bha.V_b"][w]
    stick = float(np.mean(np.abs(V) < 1e-12))
    spread = float(np.max(np.abs(V - m.steady.V_0)))
    if r.metadata["bounce_steps"] > 0:
        return "bounce", stick, float(np.mean(V))
    if spread < 1e-6:
        return "steady", stick, float(np.mean(V))
    return "stick-slip" if stick > 0.0 else "oscillating", stick, float(np.mean(V))


def main() -> None:
    ks = (0.05, 0.1, 0.2, 0.35, 0.5, 0.7, 1.0)
    mus = (0.3, 0.6, 0.8, 1.0, 1.3)
    print("nominal BM: regime (axial stick fraction, <V_b> mm/s) over k_a = k_t [1/s] x mu")
    print("k \\ mu " + "".join(f"{mu:>24}" for mu in mus))
    for k in ks:
        cells = []
        for mu in mus:
            regime, stick, V = classify(k, mu)
            cells.append(f"{regime} ({stick:.2f}, {V * 1e3:.1f})")
        print(f"{k:6} " + "".join(f"{c:>24}" for c in cells))


if __name__ == "__main__":
    main()

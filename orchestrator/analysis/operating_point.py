"""Run BM and AST at one chapter-5 operating point and compute their KPIs (Sec. 5.4)."""
from __future__ import annotations

import numpy as np

from drillcosim.solvers.chapter5 import initial_model, simulate
from drillcosim.analysis.kpis import KPIs, compute_kpis, masked_kpis
from drillcosim.presets import chapter5
from drillcosim.cosim.records import RunResult

T_END = 80.0    # s: chosen, the limit cycle of the nominal point is settled after ~20 s
T_START = 40.0  # s: start of the averaging window (whole limit cycles of ~2.5-3 s)


KPI_SIGNALS = ("bha.V_b", "bha.Omega_b", "bitrock.d", "bitrock.W_c", "bha.W_f", "bitrock.T_c",
               "bha.T_f", "pipe.T_L")
"""The record's signals of :func:`~drillcosim.analysis.kpis.compute_kpis`, in its order
(monolithic and co-simulation column names are the same)."""


def run_kpis(result: RunResult, a: float, t_start: float = T_START) -> KPIs:
    """The KPIs of a chapter-5 run record over t >= t_start."""
    return compute_kpis(result.time, *(result.values[n] for n in KPI_SIGNALS), a, t_start)


def run_kpis_on(result: RunResult, mask, a: float) -> KPIs:
    """The KPIs of a chapter-5 run record over the samples of a boolean mask."""
    return masked_kpis(mask, *(result.values[n] for n in KPI_SIGNALS), a)


def stick_fraction(result: RunResult, t_start: float = T_START) -> float:
    """Share of the window in axial stick: |V_b| below 1e-9 m/s.

    In stick the prox cancels the free velocity, V_b = v_a + G_aa lambda_a, to round-off
    (~1e-15 m/s at these forces); 1e-9 m/s is far above that and far below any slip
    velocity of the limit cycle (mm/s).
    """
    w = result.time >= t_start
    return float(np.mean(np.abs(result.values["bha.V_b"][w]) < 1e-9))


def compare_models(t_end: float = T_END, dt_out: float = 0.001, **point) -> dict:
    """BM and AST runs at the operating point ``point`` (chapter5 keywords) and their KPIs."""
    out = {}
    for model in ("BM", "AST"):
        system = chapter5(model=model, **point)
        result = simulate(initial_model(system), t_end, dt_out)
        out[model] = dict(system=system, result=result,
                          kpis=run_kpis(result, system.bitrock.bit.a) if result.ok else None)
    return out

"""Chapter 4 (Sec. 4.3.2): the AST against the BM in interbedded rock, and where the AST
run turns backwards.  Prints, at 440 kN and 80 rpm,

- per H/b: BM and AST averaged ROP and efficiency over the complete layers (4.39-4.43),
  their ratios (thesis: the AST almost doubles both) and how each run ended;
- at H = b: the time the AST run stops (backward rotation, excluded by the laws 2.6 / 4.9)
  for three time steps and two initial perturbations.

Run: python3 bench/chapter4_ast_study.py   (a few seconds)
"""
from __future__ import annotations

from drillcosim.solvers.lumped import nominal_state, simulate
from drillcosim.analysis.lumped_kpis import interbedded_kpis
from drillcosim.presets import chapter4

T_END = 1200.0   # s (chosen: at H = 10 b a BM layer takes ~190 s; several layer pairs)
SETTLE = 30.0    # s drilled in the first (soft) layer before the layers begin (Sec. 4.3.1)


def run(model: str, H_over_b: float, t_end: float = T_END, **kw):
    s = chapter4(model, H_over_b=H_over_b, n_layers=400)
    return simulate(s, t_end, U_b_start=-SETTLE * nominal_state(s).V_0, record_every=5, **kw)


def main() -> None:
    print("H/b  BM ROP [m/s]  BM eta  AST ROP [m/s]  AST eta  ROP ratio  eta ratio  AST run")
    for H_over_b in (1.0, 2.0, 5.0, 10.0):
        bm, ast = run("BM", H_over_b), run("AST", H_over_b)
        try:
            kb, ka = interbedded_kpis(bm), interbedded_kpis(ast)
        except ValueError as err:   # ParameterError: no complete layer pair
            print(f"{H_over_b:3g}  {err}  (AST: {ast.message})")
            continue
        print(f"{H_over_b:3g}  {kb['rop']:.4e}    {kb['eta']:.3f}   {ka['rop']:.4e}     "
              f"{ka['eta']:.3f}    {ka['rop'] / kb['rop']:.2f}       {ka['eta'] / kb['eta']:.2f}"
              f"       {ka['n_layers']} layers; {ast.message.split(';')[0]}")
    print("\nAST at H = b: stop time by time step and initial perturbation")
    for dt in (2e-3, 1e-3, 5e-4):
        for perturbation in (1e-4, 1e-5):
            r = run("AST", 1.0, t_end=200.0, dt=dt, perturbation=perturbation)
            print(f"  dt = {dt:g} s, perturbation {perturbation:g}: {r.message.split(';')[0]}")


if __name__ == "__main__":
    main()

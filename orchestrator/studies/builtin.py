"""The thesis's studies as built-in specifications (plain data for spec.parse_spec).

Each entry names the figures it reproduces.  Values the thesis does not print are marked
"chosen" here with the reason; everything else is quoted from the figure captions.
"""
from __future__ import annotations

import copy

from drillcosim.analysis.layer_kpis import TYPE_KPI_NAMES
from drillcosim.studies.spec import StudySpec, parse_spec

kN = 1e3
MPa = 1e6

# Chapter 4 layers: b = 22.2 mm (presets.chapter4).  A run must complete several layers of
# each type after the 30 s settling: 5 layer pairs at an ROP of at least 1.5 mm/s (the hard
# layers at 420-440 kN, chosen with margin) take 5 * 2 * H / 1.5e-3 s, plus 60 s.
_H_OVER_B = [float(k) for k in range(1, 11)]
_CH4_T_END = [round(60.0 + 10.0 * h * 0.0222 / 1.5e-3) * 1.0 for h in _H_OVER_B]

BUILTIN = {
    "ch2_operating": dict(
        name="ch2_operating", family="chapter2",
        description="Figs. 2.8-2.10: ROP and drilling efficiency against W_0 and Omega_0 in "
                    "wells inclined by Theta = 0, 45, 90 deg, BM and AST with Delta = 0 and 1.",
        # W_0 161-231 kN: the range Sec. 2.3 pairs with H_0 370-440 kN (docs/parameters.md, chapter 2);
        # 50-120 rpm: the speeds of Figs. 2.12-2.13 (chosen: the axes are not printed).
        grid=dict(product={"Theta_deg": [0.0, 45.0, 90.0],
                           "W_0": [w * kN for w in range(161, 232, 10)],
                           "rpm": [float(r) for r in range(50, 121, 10)]},
                  zip=[{"model": ["BM", "AST", "AST"], "Delta": [0.0, 0.0, 1.0]}]),
        series=dict(every=0.01, where=[{"W_0": 171 * kN, "rpm": 80.0}])),
    "ch2_tool_design": dict(
        name="ch2_tool_design", family="chapter2",
        description="Figs. 2.12-2.13: AST drilling efficiency over lead angle and spring "
                    "stiffness at 50 and 120 rpm, W_0 = 201 kN, Theta = 0, 45, 90 deg.",
        # Delta = 0 (chosen: not printed for these figures; friction below the tool, the
        # less favourable case of Fig. 2.10); ranges beta 10-70 deg, K_b 50-11133 kN/m (Sec. 2.4).
        fixed={"model": "AST", "W_0": 201 * kN, "Delta": 0.0},
        kpis=["rop", "efficiency", "n_cycles"],
        grid=dict(product={"rpm": [50.0, 120.0], "Theta_deg": [0.0, 45.0, 90.0],
                           "bha.K_b": [k * kN for k in (50.0, 200.0, 500.0, 1000.0, 1522.5,
                                                        3000.0, 6000.0, 11133.0)],
                           "bha.beta_deg": [float(b) for b in range(10, 71, 5)]})),
    "ch4_layers": dict(
        name="ch4_layers", family="chapter4",
        description="Figs. 4.9, 4.12-4.15, B.1: layered-formation KPIs against H/b in 1..10, "
                    "H_0 = 420 and 440 kN, 80 rpm, BM and AST.",
        fixed={"rpm": 80.0},
        # no_cut: the AST turns backwards at ~55 s (drillcosim.solvers.lumped); the blades then cut
        # nothing behind the cut front instead of stopping the run (status recorded).
        run={"backward": "no_cut"},
        grid=dict(product={"model": ["BM", "AST"], "H_0": [420 * kN, 440 * kN]},
                  zip=[{"H_over_b": _H_OVER_B, "t_end": _CH4_T_END}])),
    "ch5_operating": dict(
        name="ch5_operating", family="chapter5",
        description="Figs. 5.10-5.12, 5.14: distributed BM and AST over the operating grid "
                    "H_0 x Omega_0, hard (120 MPa) and soft (60 MPa) rock, L = 1000 m.",
        fixed={"L": 1000.0},
        grid=dict(product={"rock": [120 * MPa, 60 * MPa], "model": ["BM", "AST"],
                           "H_0": [h * kN for h in (16.9, 39.6, 56.6, 73.6, 96.2)],
                           "rpm": [30.0, 60.0, 120.0]}),
        series=dict(every=0.005, where=[{"H_0": 56.6 * kN, "rpm": 60.0, "rock": 120 * MPa},
                                        {"H_0": 16.9 * kN, "rock": 60 * MPa}])),
    "ch5_tuning": dict(
        name="ch5_tuning", family="chapter5",
        description="Figs. 5.17-5.18: AST tuning grid (5.50): K_b x beta over L x rock, "
                    "H_0 = 56.6 kN, 60 rpm.",
        fixed={"model": "AST", "H_0": 56.6 * kN, "rpm": 60.0},
        grid=dict(product={"L": [700.0, 1000.0, 1500.0], "rock": [60 * MPa, 90 * MPa, 120 * MPa],
                           "bha.K_b": [k * kN for k in (456.7, 1065.7, 1522.5, 1979.2)],
                           "bha.beta_deg": [15.0, 30.0, 45.0, 60.0]})),
    "ch5_robustness": dict(
        name="ch5_robustness", family="chapter5",
        description="Figs. 5.19-5.26: BM, standard AST (1522.5 kN/m, 45 deg) and tuned AST "
                    "(1979.2 kN/m, 30 deg) over L x rock, H_0 in {56.6, 16.9} kN, 60 and 120 rpm.",
        grid=dict(product={"rpm": [60.0, 120.0], "H_0": [56.6 * kN, 16.9 * kN],
                           "L": [700.0, 1000.0, 1500.0],
                           "rock": [r * MPa for r in (60.0, 72.0, 90.0, 120.0)]},
                  zip=[{"tag.design": ["BM", "standard", "tuned"], "model": ["BM", "AST", "AST"],
                        "bha.K_b": [1522.5 * kN, 1522.5 * kN, 1979.2 * kN],
                        "bha.beta_deg": [45.0, 45.0, 30.0]}])),
    "rig_control": dict(
        name="rig_control", family="chapter5",
        description="Rig speed control against the downhole tool: the prescribed speed "
                    "(5.5b) and the stiff, SoftTorque and Z-Torque top drives, BM and AST, "
                    "over an operating map H_0 x Omega_0, hard (120 MPa) and soft (60 MPa) "
                    "rock, L = 1000 m.",
        # the corners and centre of the ch5_operating map (chosen: the torsional response
        # changes over it, and 3 x 3 keeps the 4 x 2 x 2 factors affordable)
        fixed={"L": 1000.0},
        grid=dict(product={"topdrive": ["prescribed", "stiff", "softtorque", "ztorque"],
                           "model": ["BM", "AST"], "rock": [120 * MPa, 60 * MPa],
                           "H_0": [h * kN for h in (16.9, 56.6, 96.2)],
                           "rpm": [30.0, 60.0, 120.0]}),
        series=dict(every=0.005, where=[{"H_0": 56.6 * kN, "rpm": 60.0, "rock": 120 * MPa}])),
    "deviated_layered": dict(
        name="deviated_layered", family="chapter5", solver="cosim",
        description="Beyond the thesis: distributed BM and AST with the pipe on a build-and-hold "
                    "path (soft-string wall friction, drillpipe.deviation) to 0, 30, 60, 90 deg "
                    "and the chapter-2 stabilizer friction at that inclination (BhaLumped), "
                    "drilling the chapter-4 interbedded formation (Table 4.1 beds, H = b), "
                    "at chapter-5 operating points, L = 1000 m; KPIs over the window and per "
                    "rock type (soft / hard beds, drillcosim.analysis.layer_kpis).",
        # The co-simulation: the lumped BHA with the stabilizer friction has no monolithic
        # twin under the distributed pipe (and BhaAst, the monolithic solver's BHA, needs a
        # path ending vertical).  H_0 (chosen among the ch5_operating values): the bit's
        # steady weight W_b0 = W_g - H_0 of Appendix C.1 must exceed the hard beds' contact
        # strength n sigma a l_n = 155.5 kN (5.8a, 200 MPa) for the bit to drill through
        # them, so H_0 < 51.2 kN: 16.9 and 39.6 kN; 56.6 kN (W_b0 = 150.1 kN, the nominal
        # point) stays in the grid to show the stall in the first hard bed; 73.6 kN and
        # above lift the bit off the 150 MPa beds (the steady state C.7 has V_0 <= 0).
        # Run length: the chapter-5 80 s, KPIs over 40-80 s (RUN_DEFAULTS): the 48 runs took
        # 665 s on two workers of a shared machine (README, "Deviated wells"), within the
        # ~20 min such a study may take, so neither grid nor run length is cut.
        fixed={"L": 1000.0, "interbedded": True},
        run={"bha": "lumped"},
        kpis=["rop", "doc", "efficiency", "contact_ratio", "mse", "stick_fraction",
              "torsional_stick", "omega_b_peak", "t0_fluctuation", "t0_mean", "hook_load",
              *TYPE_KPI_NAMES],
        grid=dict(product={"inclination_deg": [0.0, 30.0, 60.0, 90.0], "model": ["BM", "AST"],
                           "H_0": [16.9 * kN, 39.6 * kN, 56.6 * kN], "rpm": [60.0, 120.0]})),
    "rig_stick_slip": dict(
        name="rig_stick_slip", family="chapter5",
        description="Rig speed control where the prescribed-speed BM sticks torsionally "
                    "(56.6 kN, 35-45 rpm, 120 MPa, L = 1000 m): the prescribed speed and "
                    "the stiff, SoftTorque and Z-Torque top drives, BM and AST.",
        # rpm: a scan of the prescribed BM at 56.6 kN over 30-50 rpm in steps of 5 (the
        # monolithic solver, KPIs over 6-18 s) has the bit stuck for 5-10 % of the time at
        # 35-45 rpm and never at 50 rpm.  Run: 18 s, KPIs over 6-18 s (chosen: the
        # prescribed BM at 45 rpm leaves the depth-of-cut bound after 19 s, tests/rig)
        fixed={"L": 1000.0, "H_0": 56.6 * kN, "rock": 120 * MPa},
        run={"t_end": 18.0, "t_start": 6.0},
        grid=dict(product={"topdrive": ["prescribed", "stiff", "softtorque", "ztorque"],
                           "model": ["BM", "AST"], "rpm": [35.0, 40.0, 45.0]}),
        series=dict(every=0.005, where=[{"rpm": 45.0}])),
}

FIGURES = {
    "ch2_operating": "Figs. 2.8-2.10", "ch2_tool_design": "Figs. 2.12-2.13",
    "ch4_layers": "Figs. 4.9, 4.12-4.15, B.1", "ch5_operating": "Figs. 5.10-5.12, 5.14",
    "ch5_tuning": "Figs. 5.17-5.18", "ch5_robustness": "Figs. 5.19-5.26",
    "rig_control": "beyond the thesis: rig speed control",
    "deviated_layered": "beyond the thesis: deviated well, interbedded rock",
    "rig_stick_slip": "beyond the thesis: rig speed control in torsional stick-slip",
}


def builtin_data(name: str) -> dict:
    """A copy of the built-in study's data (edit it for reduced versions)."""
    if name not in BUILTIN:
        from drillcosim.fmus.common.validation import ParameterError
        raise ParameterError(f"study = {name!r} is not a built-in study; choose one of "
                             f"{sorted(BUILTIN)} or give a TOML file")
    return copy.deepcopy(BUILTIN[name])


def builtin_spec(name: str) -> StudySpec:
    return parse_spec(builtin_data(name), source=f"builtin:{name}")


def resolve_spec(name_or_path: str, solver: str | None = None) -> StudySpec:
    """A built-in study by name, or a TOML spec file; ``solver`` overrides the spec's."""
    from pathlib import Path

    if name_or_path in BUILTIN:
        data = builtin_data(name_or_path)
        source = f"builtin:{name_or_path}"
    else:
        import tomllib
        path = Path(name_or_path)
        if not path.is_file():
            from drillcosim.fmus.common.validation import ParameterError
            raise ParameterError(f"study = {name_or_path!r} is neither a built-in study "
                                 f"({sorted(BUILTIN)}) nor a file")
        data = tomllib.loads(path.read_text())
        source = str(path)
        data.setdefault("name", path.stem)
    if solver:
        data["solver"] = solver
    return parse_spec(data, source=source)

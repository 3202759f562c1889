"""The chapter-5 drill string as a co-simulation system of the three FMUs.

:func:`system_description` turns a :class:`~drillcosim.presets.SystemParams` into a
system description (the TOML layout of :mod:`drillcosim.cosim.system`): the three
components with their parameters, the steady state of Appendix C.1 as initial state
(plus the same BHA velocity perturbation as :func:`drillcosim.solvers.chapter5.initial_model`),
the connections of the architecture's signal contract and the Gauss-Seidel order
pipe -> bit-rock -> BHA of Algorithm 5.1.  Optionally a rig drives the pipe's top
(:mod:`drillcosim.systems.rig`: a top drive for Omega_0, a drawworks for H_0), ahead of the
pipe in the order; without one the pipe has the prescribed Omega_0 and H_0 of (5.5).

The BHA is the chapter-5 one (BhaAst.fmu, ``bha="ast"``) or the lumped BHA of chapters 2/4
with the stabilizer friction of ``system.stabilizer`` (BhaLumped.fmu, ``bha="lumped"``),
given the chapter-5 weights: it carries M_a g above and M_b g below the tool itself (BM:
M g), W_as and W_bs, since the distributed pipe's W_L carries none (docs/architecture.md,
"Interface convention").  The chapter-5 weights are not buoyed (5.18b, 5.22b), while the
stabilizer's normal force is (2.19, B_F).  Its initial state is the same steady state,
which leaves the stabilizer friction out: with Theta > 0 the run starts off its balance.

With a survey (``system.pipe.survey``) the pipe carries its own weight and wall friction
along the path; :func:`pipe_start` turns the operating point into the whole hook-load and
surface torque of the steady state with the bit's thesis weight W_b0, and the lumped BHA's
weights are taken along the hole at the bit (M g cos I_L).  The lumped BHA's Theta must be
that inclination (the master's convention check refuses another); BhaAst is vertical, so
with it the path must end vertical.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from drillcosim.fmus.drillpipe.deviation import steady_profile
from drillcosim.fmus.drillpipe.stepper import PipeStepper
from drillcosim.fmus.drillpipe.survey import parse_survey, sample
from drillcosim.fmus.rig.tuning import first_mode_frequency
from drillcosim.presets import SystemParams
from drillcosim.solvers.steady_state import steady_state
from drillcosim.systems.rig import add_rig

FMU_FILES = {"pipe": "DrillPipe.fmu", "bitrock": "BitRock.fmu", "bha": "BhaAst.fmu"}
BHA_FILES = {"ast": "BhaAst.fmu", "lumped": "BhaLumped.fmu"}

# The pipe -> BHA half of the interface: forces (Algorithm 5.1) or incoming waves.
FORCE_COUPLING = (("pipe.W_L", "bha.W_L"), ("pipe.T_L", "bha.T_L"))
WAVE_COUPLING = (("pipe.alpha_a_L", "bha.alpha_a_L"), ("pipe.alpha_t_L", "bha.alpha_t_L"))
# The rest of the architecture's signal contract, the same for every chapter.
CONNECTIONS = (
    ("bha.V_L", "pipe.V_L"), ("bha.Omega_L", "pipe.Omega_L"),
    ("bitrock.W_c", "bha.W_c"), ("bitrock.T_c", "bha.T_c"),
    ("bitrock.W_f_max", "bha.W_f_max"), ("bitrock.f_ratio", "bha.f_ratio"),
    ("bha.V_b", "bitrock.V_b"), ("bha.Omega_b", "bitrock.Omega_b"),
    ("bha.U_b", "bitrock.U_b"), ("bha.Phi_b", "bitrock.Phi_b"),
    ("bha.W_f", "bitrock.W_f"), ("bha.T_f", "bitrock.T_f"),
)

# Recorded by default: the Real signals of the KPIs and plots (the Integer diagnostics
# bha.prox_iter and bitrock.layer cost one more FMI call per component and step; ask for
# them with ``outputs``).
OUTPUTS = ("bha.V_b", "bha.Omega_b", "bha.V_L", "bha.Omega_L", "bha.U_b", "bha.Phi_b",
           "bha.W_f", "bha.T_f", "bitrock.d", "bitrock.W_c", "bitrock.T_c",
           "bitrock.W_f_max", "bitrock.f_ratio", "pipe.W_L", "pipe.T_L", "pipe.T_0", "pipe.V_0")


def parameter_values(obj, prefix: str = "") -> dict:
    """Scalar fields of a parameter dataclass by FMU parameter name (nested: 'bit.a')."""
    out = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out.update(parameter_values(value, f"{prefix}{f.name}."))
        elif isinstance(value, (int, float, str)) and not isinstance(value, bool):
            out[prefix + f.name] = value
    return out


def rock_parameters(bitrock) -> dict:
    """The bit-rock FMU's rock parameters: homogeneous (epsilon, sigma, mu) or layers JSON."""
    layers = bitrock.layers
    if len(layers) == 1:
        x = layers[0]
        return {"epsilon": x.epsilon, "sigma": x.sigma, "mu": x.mu, "layers": ""}
    rows = [{"epsilon": x.epsilon, "sigma": x.sigma, "mu": x.mu,
             **({} if math.isinf(x.thickness) else {"thickness": x.thickness})} for x in layers]
    return {"layers": json.dumps(rows)}


def system_description(system: SystemParams, fmu_dir, t_end: float, macro_step: float | None = None,
                       algorithm: str = "gauss-seidel", dV_b: float = 1e-4,
                       outputs=OUTPUTS, coupling: str = "force", bha: str = "ast",
                       topdrive: dict | None = None, drawworks: dict | None = None) -> dict:
    """The system description dict (see the module doc); macro_step defaults to the PDE step.

    ``coupling``: "force" exchanges W_L, T_L (Algorithm 5.1); "wave" sends the pipe's
    incoming Riemann invariants and lets the BHA close the transmission line
    (fmus/bha_ast/slave.py), stable for macro steps well above the PDE step; only the
    chapter-5 BHA has it.  ``bha``: "ast" (BhaAst.fmu) or "lumped" (BhaLumped.fmu).
    ``topdrive`` / ``drawworks``: None (prescribed Omega_0 / H_0) or TopDrive / Drawworks
    parameter values over those of :func:`rig_defaults`.
    """
    if bha not in BHA_FILES or (bha == "lumped" and coupling != "force"):
        raise ValueError(f"bha = {bha!r}, coupling = {coupling!r}: choose bha in "
                         f"{sorted(BHA_FILES)}; the lumped BHA takes the force coupling only")
    ss = steady_state(system.pipe, system.bha, system.bitrock, system.rig)
    dt = system.pipe.dt
    V_init = ss.V_0 + dV_b
    fmu_dir = Path(fmu_dir)
    H_0, T_0, cos_L = pipe_start(system, ss)
    pipe = {**parameter_values(system.pipe), "V_ss": ss.V_0, "H_ss": H_0,
            "Omega_ss": ss.Omega_0, "T0_ss": T_0, "H_0": H_0, "Omega_0": system.rig.Omega_0}
    br = system.bitrock
    bitrock = {**parameter_values(br.bit, "bit."), **rock_parameters(br), "doc_model": br.doc_model,
               "n_theta": br.n_theta, "dt": dt, "V_ss": ss.V_0, "Omega_ss": ss.Omega_0}
    init = {"dt": dt, "Omega_init": ss.Omega_0, "U_L_init": ss.U_L0, "W_f_init": ss.W_f0,
            "T_f_init": ss.T_f0}
    if bha == "ast":
        bha_params = {**parameter_values(system.bha), **init, "V_init": V_init,
                      "coupling": coupling, "Z_a": system.pipe.Z_a, "Z_t": system.pipe.Z_t}
    else:
        bha_params = {**lumped_bha_weights(system.bha, cos_L), **init, **parameter_values(system.bha),
                      **parameter_values(system.stabilizer), "V_L_init": V_init,
                      "V_b_init": V_init}
    interface = {"force": FORCE_COUPLING, "wave": WAVE_COUPLING}[coupling]
    files = {**FMU_FILES, "bha": BHA_FILES[bha]}
    description = {
        "start_time": 0.0, "stop_time": float(t_end),
        "macro_step": float(dt if macro_step is None else macro_step),
        "algorithm": algorithm, "order": ["pipe", "bitrock", "bha"],
        "outputs": list(outputs), "connections": [list(c) for c in interface + CONNECTIONS],
        "components": {
            name: {"fmu": str(fmu_dir / files[name]), "parameters": params}
            for name, params in (("pipe", pipe), ("bitrock", bitrock), ("bha", bha_params))},
    }
    if topdrive is None and drawworks is None:
        return description
    return add_rig(description, fmu_dir, topdrive, drawworks, *rig_defaults(system, ss))


def stick_slip_frequency(system: SystemParams) -> float:
    """omega_s [rad/s] of the chapter-5 string: the first torsional mode of the pipe fixed
    at the top with the BHA's inertia I_a + I_b at the bottom
    (:func:`drillcosim.fmus.rig.tuning.first_mode_frequency`)."""
    p, bha = system.pipe, system.bha
    return first_mode_frequency(p.L, p.c_t, p.rho * p.J * p.L, bha.I_a + bha.I_b)


def rig_defaults(system: SystemParams, ss) -> tuple[dict, dict]:
    """The TopDrive and Drawworks values the chapter-5 string gives (drillcosim.systems.rig):
    the pipe's Z = J G / c_t and omega_s, the steady start of Appendix C.1 (Omega_0 and the
    surface torque T_0 of :func:`pipe_start`), the pipe's step; the drawworks' W_string,
    H_max = W_string, W_set = W_string - H_0 and H_init = H_0 with H_0 the hook-load of
    :func:`pipe_start`, so that "wob" holds the prescribed hook-load.

    W_string is the hook-load with the bit off bottom.  Vertical pipe without a survey
    (5.2b carries no pipe weight): the BHA's weight W_g (C.7), so W_set = W_g - H_0 is the
    bit's static weight.  Surveyed pipe: :func:`string_weight`, the string's weight along
    the path, so W_set is the bit's weight there too (W_b0 up to the change of the wall
    drag between on and off bottom)."""
    H_0, T_0, _ = pipe_start(system, ss)
    W_string = (string_weight(system, ss) if system.pipe.survey
                else system.bha.M * system.bha.g)
    topdrive = {"Z": system.pipe.Z_t, "omega_s": stick_slip_frequency(system),
                "dt": system.pipe.dt, "Omega_init": ss.Omega_0, "T0_init": T_0,
                "Omega_set": system.rig.Omega_0}
    drawworks = {"W_string": W_string, "H_max": W_string, "W_set": W_string - H_0,
                 "H_init": H_0, "dt": system.pipe.dt}
    return topdrive, drawworks


def lumped_bha_weights(bha, cos_L: float = 1.0) -> dict:
    """BhaLumped's W_as, W_bs carrying the chapter-5 weights of a BHAParams itself: the
    gravity loads of BhaAst (BHAParams.gravity_loads: BM M g, AST M_a g and M_b g), the
    lower one unused by BM (set to 0), times cos_L, the cosine of the hole's inclination at
    the bit (the axial component; 1 for the vertical string)."""
    loads = bha.gravity_loads
    W_as = loads[0] if cos_L == 1.0 else loads[0] * cos_L
    W_bs = (loads[1] if cos_L == 1.0 else loads[1] * cos_L) if len(loads) > 1 else 0.0
    return {"W_as": W_as, "W_bs": W_bs}


def pipe_start(system: SystemParams, ss) -> tuple[float, float, float]:
    """(hook-load H_0, surface torque T_0, cos I_L) of the pipe's start at the steady state
    ss of Appendix C.1.

    Without a survey: the rig's H_0, T_00 = T_L0 + k_t rho J Omega_0 L and 1.  With one the
    pipe carries its weight and wall drag (drillpipe.deviation) and the BHA its weight along
    the hole's axis at the bit, M g cos I_L; the bit keeps the thesis's steady weight W_b0,
    so the pipe's end force is W_L0 + M g (1 - cos I_L) and H_0, T_0 come from the steady
    torque-and-drag profile integrated up from (that force, T_L0): the rig's H_0 is then the
    whole hook-load of the operating point.
    """
    if not system.pipe.survey:
        return system.rig.H_0, ss.T_00, 1.0
    cos_L = _cos_end(system)
    W_L = ss.W_L0 + sum(system.bha.gravity_loads) * (1.0 - cos_L)
    H_0, T_0 = _top_loads(system, ss, W_L, ss.T_L0)
    return H_0, T_0, cos_L


def string_weight(system: SystemParams, ss) -> float:
    """The hook-load of a surveyed string with the bit off bottom [N]: the BHA hanging from
    the pipe with its weight along the hole at the bit (end force -M g cos I_L, no torque on
    the bit) and the pipe moving as at the steady state ss (V_0, Omega_0), so that it carries
    its weight along the path, B_F rho A g cos I, less the same kind of wall drag and
    damping as in drilling (drillpipe.deviation.steady_profile).  This is what an
    auto-driller reads as the string's weight before it sets a weight on bit."""
    W_L = -sum(system.bha.gravity_loads) * _cos_end(system)
    return _top_loads(system, ss, W_L, 0.0)[0]


def _cos_end(system: SystemParams) -> float:
    """cos I_L, the cosine of the surveyed path's inclination at the bit."""
    return math.cos(sample(parse_survey(system.pipe.survey), [system.pipe.L]).inc[0])


def _top_loads(system: SystemParams, ss, W_L: float, T_L: float) -> tuple[float, float]:
    """(hook-load, surface torque) of the surveyed pipe's steady profile at (ss.V_0,
    ss.Omega_0) with the end force W_L and torque T_L at the bit."""
    pipe = PipeStepper(system.pipe)
    W, T = steady_profile(system.pipe, pipe.grid, pipe.dev_a, pipe.dev_t, ss.V_0, ss.Omega_0,
                          W_L, T_L, False)
    return -float(W[0]), float(T[0])


def _toml_value(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return str(v)


def write_system_file(data: dict, path) -> Path:
    """Write a system description dict as TOML (the format :func:`drillcosim.cosim.system.load_system` reads)."""
    lines = [f"{k} = {_toml_value(data[k])}" for k in
             ("start_time", "stop_time", "macro_step", "algorithm", "order", "outputs")]
    lines.append("connections = [")
    lines += [f"    {_toml_value(c)}," for c in data["connections"]]
    lines.append("]")
    for name, comp in data["components"].items():
        lines += ["", f"[components.{name}]", f"fmu = {_toml_value(comp['fmu'])}",
                  f"[components.{name}.parameters]"]
        lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in comp["parameters"].items()]
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path

"""Build TopDriveC.fmu, the top-drive controller in C (topdrive.c), for the tests.

The model description is generated here from :data:`VARIABLES`; the value references are
topdrive.c's enum (the order of the list).  The binary is compiled with the machine's C
compiler (:func:`drillcosim.cosim.fmi_shim.compiler`) and fmpy's FMI 2.0 headers, with -O2
but without -ffast-math, and with -ffp-contract=off: a fused multiply-add rounds once where
the written expression a * b + c rounds twice, and GCC fuses them by default in its GNU
dialects whenever the target has FMA.  -std=c99 alone turns fusing off in GCC, but not in
every compiler or dialect, so it is said explicitly.  (Built with -std=gnu11 -march=native
on an FMA machine, the speeds differ from the Python equations by up to 8e-16 relative in
271-300 of 300 steps; with the flags here, in none.)
"""
from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import fmpy

from drillcosim.cosim.fmi_shim import compiler

HERE = Path(__file__).parent
SOURCE = HERE / "topdrive.c"
CFLAGS = ("-shared", "-fPIC", "-O2", "-ffp-contract=off", "-std=c99", "-Wall", "-Wextra",
          "-Werror")

# (name, type, causality, start, description); value reference = index.  The starts are
# test values for a C toy, not a particular rig.
VARIABLES = (
    ("J_td", "Real", "parameter", 2000.0, "rotor and gear inertia [kg m2]"),
    ("kp", "Real", "parameter", 1e5, "proportional gain [N m s/rad]"),
    ("ki", "Real", "parameter", 1e6, "integral gain [N m/rad]"),
    ("T_max", "Real", "parameter", 1e5, "motor torque limit [N m]"),
    ("Z", "Real", "parameter", 400.0, "pipe torsional impedance J G / c_t (ztorque) [N m s/rad]"),
    ("tau_f", "Real", "parameter", 1.0, "time constant of the torque filter (ztorque) [s]"),
    ("dt", "Real", "parameter", 1e-3, "internal step [s]"),
    ("Omega_init", "Real", "parameter", 6.283185307179586, "initial rotor speed [rad/s]"),
    ("T0_init", "Real", "parameter", 0.0, "initial (steady) surface torque [N m]"),
    ("T_0", "Real", "input", 0.0, "surface torque of the pipe [N m]"),
    ("Omega_set", "Real", "input", 6.283185307179586, "speed set-point [rad/s]"),
    ("Omega_0", "Real", "output", None, "rotor speed, the pipe's surface speed [rad/s]"),
    ("T_m", "Real", "output", None, "motor torque of the last internal step [N m]"),
    ("saturated", "Integer", "output", None, "1 if an internal step of the last step saturated"),
    ("controller", "String", "parameter", "stiff", "stiff, softtorque or ztorque"),
)
GAINS_MIN = {"kp": 0.0, "ki": 0.0}


def model_description() -> str:
    rows, outputs = [], []
    for vr, (name, typ, causality, start, text) in enumerate(VARIABLES):
        if causality == "output":
            outputs.append(vr + 1)
            attrs = 'variability="%s" initial="calculated"' % (
                "discrete" if typ == "Integer" else "continuous")
            element = f"<{typ}/>"
        else:
            attrs = ('variability="fixed" initial="exact"' if causality == "parameter"
                     else 'variability="continuous"')
            value = start if typ == "String" else repr(start)
            lo = f' min="{GAINS_MIN[name]!r}"' if name in GAINS_MIN else ""
            element = f"<{typ} start={quoteattr(value)}{lo}/>"
        rows.append(f'    <ScalarVariable name="{name}" valueReference="{vr}" '
                    f'causality="{causality}" {attrs}\n      description={quoteattr(text)}>'
                    f'{element}</ScalarVariable>')
    unknowns = "".join(f'<Unknown index="{i}" dependencies=""/>' for i in outputs)
    initial = "".join(f'<Unknown index="{i}"/>' for i in outputs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TopDriveC"
  guid="{{5d0c1f4e-8a7b-4c1e-9f2d-70bd11e0c0de}}"
  description="Top drive with a stiff, soft-torque or Z-Torque speed controller (tests/fmi/topdrive.c)"
  generationTool="tests/fmi/topdrive_c.py" variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TopDriveC" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0.0" stepSize="1e-3"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>{unknowns}</Outputs>
    <InitialUnknowns>{initial}</InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def build_topdrive_fmu(dest) -> Path | None:
    """TopDriveC.fmu built into ``dest``; None if the machine has no C compiler."""
    cc = compiler()
    if cc is None:
        return None
    dest = Path(dest)
    binary = dest / "topdrive_build" / "TopDriveC.so"
    binary.parent.mkdir(parents=True, exist_ok=True)
    headers = Path(fmpy.__file__).parent / "c-code"
    cmd = [cc, *CFLAGS, f"-I{headers}", str(SOURCE), "-o", str(binary), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling {SOURCE.name} failed ({' '.join(cmd)}):\n{proc.stderr}")
    fmu = dest / "TopDriveC.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", model_description())
        z.write(binary, "binaries/linux64/TopDriveC.so")
    return fmu

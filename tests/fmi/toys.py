"""Build the toy FMUs of the FMI tests (each build takes well under a second)."""
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy

from drillcosim.cosim.build import build_fmu

HERE = Path(__file__).parent
TOYS = ("toy_mass", "toy_spring", "toy_fail")

_FAULT_MD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ToyFault" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
  description="Answers fmi2Discard, fmi2Error or fmi2Fatal at t &gt;= t_fault (toy_fault.c)"
  generationTool="tests/fmi/toys.py" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="ToyFault" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="t_fault" valueReference="0" causality="parameter" variability="fixed"
      initial="exact" description="start time of the first failing step"><Real start="1.0"/></ScalarVariable>
    <ScalarVariable name="status" valueReference="1" causality="parameter" variability="fixed"
      initial="exact" description="status of the failing step: 2 discard, 3 error, 4 fatal"><Integer start="2"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous"
      description="any input"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output" variability="continuous"
      initial="calculated" description="end time of the last completed step"><Real/></ScalarVariable>
    <ScalarVariable name="u_last" valueReference="4" causality="output" variability="continuous"
      initial="calculated" description="input u of the last completed step"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="4" dependencies=""/><Unknown index="5" dependencies=""/></Outputs>
    <InitialUnknowns><Unknown index="4"/><Unknown index="5"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def build_toys(dest) -> dict[str, Path]:
    """{"toy_mass": .../ToyMass.fmu, ...} built into ``dest``."""
    return {name: build_fmu(HERE / f"{name}.py", dest) for name in TOYS}


def build_fault_fmu(dest) -> Path:
    """ToyFault.fmu from toy_fault.c (needs a C compiler, ``cc``), built into ``dest``."""
    dest = Path(dest)
    stage = dest / "toy_fault_build"
    binary = stage / "binaries" / "linux64" / "ToyFault.so"
    binary.parent.mkdir(parents=True, exist_ok=True)
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([shutil.which("cc") or "cc", "-shared", "-fPIC", "-O1", "-Wall", "-Werror",
                    f"-I{headers}", str(HERE / "toy_fault.c"), "-o", str(binary)], check=True)
    fmu = dest / "ToyFault.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", _FAULT_MD)
        z.write(binary, "binaries/linux64/ToyFault.so")
    return fmu

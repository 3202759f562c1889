"""A raw FMI 2.0 caller for the status tests: fmpy's FMU2Slave with a logger per
instance, every call answering (status, value, log messages of that call) instead of
raising.  Run inside a subprocess (a crash of the host must not take pytest with it)."""
from __future__ import annotations

import ctypes
import zipfile

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

OK, WARNING, DISCARD, ERROR, FATAL = range(5)


def has_front(fmu: str) -> bool:
    """True if the FMU's linux64 binary is drillcosim's front over pythonfmu's library
    (drillcosim.cosim.fmi_shim), which answers refused calls with fmi2Error."""
    from drillcosim.cosim.fmi_shim import INNER_NAME
    return f"binaries/linux64/{INNER_NAME}" in zipfile.ZipFile(fmu).namelist()


class Instance:
    """One FMU instance; ``call(name, *args)`` -> (status, value, [(status, message)])."""

    def __init__(self, fmu: str, unzip_dir: str, name: str = "probe", logging_on: bool = True):
        md = self.md = read_model_description(fmu)
        self.vars = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip_dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.log: list[tuple[int, str]] = []

        def logger(env, instance, status, category, message):
            self.log.append((status, message.decode("utf-8", "replace").replace("%%", "%")))

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks = callbacks
        self.fmu.instantiate(callbacks=callbacks, loggingOn=logging_on)

    def vr(self, *names: str) -> list[int]:
        return [self.vars[n].valueReference for n in names]

    def names(self, causality: str, fmi_type: str = "Real") -> list[str]:
        return [v.name for v in self.md.modelVariables
                if v.causality == causality and v.type == fmi_type]

    def call(self, name: str, *args):
        mark = len(self.log)
        try:
            value, status = getattr(self.fmu, name)(*args), OK
        except FMICallException as exc:
            value, status = None, exc.status
        return status, value, self.log[mark:]

    def get_fmu_state(self):
        """fmi2GetFMUstate as ``call`` answers, but the state pointer is returned whatever
        the status (fmpy's wrapper drops it when the call is refused)."""
        from fmpy.fmi2 import fmi2FMUstate
        state, mark = fmi2FMUstate(), len(self.log)
        status = self.fmu.dll.fmi2GetFMUstate(self.fmu.component, ctypes.byref(state))
        return status, state, self.log[mark:]

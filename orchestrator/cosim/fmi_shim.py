"""The linux64 binary of the project's FMUs: a C front over pythonfmu's library that lets
the Python slave answer fmi2Error (fmi_shim.c; pythonfmu 0.7 answers fmi2OK, fmi2Discard
or, for any Python exception, fmi2Fatal).

:func:`install` compiles fmi_shim.c with the machine's C compiler (``$CC``, else ``cc``,
else ``gcc``; FMI headers from fmpy), moves pythonfmu's ``binaries/linux64/<id>.so`` to
``binaries/linux64/`` :data:`INNER_NAME` and puts the front in its place.  The slave finds
the front's status function (:data:`drillcosim.fmus.common.fmi.SHIM_STATUS_FUNCTION`) in
the loaded binary.  Without a compiler, or when building on anything but x86-64 Linux
(pythonfmu's linux64 binary is x86-64), the FMU keeps pythonfmu's binary; so do win64
and every other platform.  There the slave answers a refused call as pythonfmu allows:
fmi2OK (fmi2Discard for doStep) with an fmi2Error log message, and the error state.
"""
from __future__ import annotations

import functools
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from drillcosim.fmus.common.fmi import SHIM_STATUS_FUNCTION

SOURCE = Path(__file__).with_name("fmi_shim.c")
INNER_NAME = "libpythonfmu-export.so"
"""pythonfmu's library inside the FMU, beside the front (pythonfmu's own file name)."""


class ShimError(RuntimeError):
    """The front could not be compiled or installed; the message says why."""


def compiler() -> str | None:
    """The C compiler to build the front with: ``$CC`` if set, else ``cc`` or ``gcc`` on
    the PATH; None if there is none, or if this machine cannot build linux64 binaries."""
    if not (sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64")):
        return None
    cc = os.environ.get("CC")
    if cc:
        found = shutil.which(cc)
        if found is None:
            raise ShimError(f"CC = {cc!r} is not an executable on the PATH; unset CC or name "
                            f"a C compiler")
        return found
    return shutil.which("cc") or shutil.which("gcc")


@functools.cache
def compile_shim(cc: str) -> bytes:
    """The front compiled by ``cc`` (once per process and compiler)."""
    import fmpy

    headers = Path(fmpy.__file__).parent / "c-code"
    if not (headers / "fmi2Functions.h").is_file():
        raise ShimError(f"fmpy's FMI 2.0 headers are missing: no {headers / 'fmi2Functions.h'}")
    with tempfile.TemporaryDirectory(prefix="drillcosim_shim_") as tmp:
        out = Path(tmp) / "shim.so"
        cmd = [cc, "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-fvisibility=hidden",
               f"-I{headers}", f'-DINNER_NAME="{INNER_NAME}"',
               f"-DSTATUS_FUNCTION={SHIM_STATUS_FUNCTION}", str(SOURCE), "-o", str(out),
               "-ldl", "-pthread"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise ShimError(f"compiling {SOURCE.name} failed ({' '.join(cmd)}):\n{proc.stderr}")
        return out.read_bytes()


def _like(item: zipfile.ZipInfo, name: str) -> zipfile.ZipInfo:
    """An archive entry ``name`` with the date, mode and compression of ``item``."""
    new = zipfile.ZipInfo(name, item.date_time)
    new.external_attr, new.compress_type = item.external_attr, item.compress_type
    return new


def install(fmu: Path, ident: str) -> bool:
    """Put the front before pythonfmu's linux64 binary of ``fmu`` (model identifier
    ``ident``), rewriting the archive; False, with the FMU unchanged, if there is no
    compiler (:func:`compiler`)."""
    cc = compiler()
    if cc is None:
        return False
    shim = compile_shim(cc)
    binary = f"binaries/linux64/{ident}.so"
    fmu = Path(fmu)
    tmp = fmu.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(fmu) as src:
        names = src.namelist()
        if binary not in names:
            raise ShimError(f"{fmu}: no {binary} to put the front before")
        if f"binaries/linux64/{INNER_NAME}" in names:
            raise ShimError(f"{fmu}: binaries/linux64/{INNER_NAME} exists already")
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
            for item in src.infolist():
                data = src.read(item)
                if item.filename == binary:
                    dst.writestr(_like(item, binary), shim)
                    item = _like(item, f"binaries/linux64/{INNER_NAME}")
                dst.writestr(item, data)
    tmp.replace(fmu)
    return True

"""Run a system description with libcosim (libcosimpy), as an independent master.

libcosim's fixed-step algorithm (libcosim src/cosim/algorithm/fixed_step_algorithm.cpp)
is Jacobi: every macro step it calls doStep on all simulators in parallel (a thread
pool), waits, and only then transfers each connection's output to its input.  Its
initialization sets start values, enters initialization mode, transfers the
connections (outputs in initialization mode), exits initialization mode and
transfers once more, as :mod:`drillcosim.cosim.master` does.  So libcosim reproduces
the master's ``algorithm = "jacobi"``; it has no Gauss-Seidel fixed-step algorithm,
and a Gauss-Seidel system is refused here rather than silently run as Jacobi.

Time in libcosim is an integer number of nanoseconds: the macro step must be whole
nanoseconds, and libcosimpy's ``from_step_size`` starts at t = 0.  The FMUs get
t_k = (k h_ns) / 1e9 and dt_k = t_{k+1} - t_k in doubles (libcosim's
to_double_duration), which differs from the master's h by an ulp at some steps, so
the two masters agree to round-off, not bit for bit.  libcosim calls the FMUs from
its worker threads; pythonfmu takes the GIL itself.
The record holds t_1 .. t_N: libcosimpy initializes inside the first ``step`` call,
so the initial outputs are not observable through it.  It is kept in memory, in the
master's chunks and within its bound (:class:`drillcosim.cosim.records.Recorder`).
"""
from __future__ import annotations

from pathlib import Path

from drillcosim.cosim.master import init_numba_in_host
from drillcosim.cosim.records import RecordError, Recorder, RunResult
from drillcosim.cosim.system import System, load_system


def simulate_libcosim(system: System | str | Path, log_level: str = "WARNING",
                      package=None) -> RunResult:
    """Run ``system`` with libcosim's fixed-step (Jacobi) algorithm; return the record on
    t_1 .. t_N (status "failed" and the rows so far if a step fails).

    ``log_level`` sets libcosim's (process-wide) log level: TRACE, DEBUG, INFO,
    WARNING, ERROR or FATAL.  With ``package``, the SSP package ``system`` was read from
    (:mod:`drillcosim.cosim.ssp`), libcosim's SSP loader reads the components, their
    values and the connections from the package instead.
    """
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    system = _checked(system)
    init_numba_in_host()
    log_output_level(CosimLogLevel[log_level])
    execution, observer, index, variables = _execution(system, package)
    status, message, recorder = _steps(system, execution, observer, index, variables)
    columns = recorder.columns()
    return RunResult(time=columns.pop("time"), values=columns, status=status, message=message,
                     metadata=dict(system=system.describe(), master="libcosim fixed-step (Jacobi)",
                                   rows=recorder.rows))


def _checked(system) -> System:
    """The system, if libcosim can run it as the master would (module doc)."""
    if not isinstance(system, System):
        system = load_system(system)
    if system.algorithm != "jacobi":
        raise ValueError(f"{system.source}: libcosim's fixed-step algorithm is Jacobi; "
                         f"set algorithm = 'jacobi' to compare (got {system.algorithm!r})")
    h_ns = round(system.macro_step * 1e9)
    if h_ns < 1 or abs(system.macro_step * 1e9 - h_ns) > 1e-3:
        raise ValueError(f"{system.source}: macro_step = {system.macro_step!r} s is not a whole "
                         f"number of nanoseconds")
    if system.start_time != 0.0:
        raise ValueError(f"{system.source}: libcosimpy runs start at t = 0, "
                         f"start_time = {system.start_time!r}")
    return system


def _execution(system: System, package=None):
    """libcosim's execution with the components, their start values and the connections,
    given one by one or read by libcosim's SSP loader from ``package``; returns (execution,
    last-value observer, slave index by name, variables by name)."""
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    h_ns = round(system.macro_step * 1e9)
    if package is None:
        execution = CosimExecution.from_step_size(h_ns)
    else:
        execution = CosimExecution.from_ssp_file(str(package), h_ns)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    variables = {c.name: {v.name: v for v in read_model_description(str(c.fmu)).modelVariables}
                 for c in system.components}
    if package is None:
        index = _add_system(execution, system, variables)
    else:
        index = {c.name: execution.slave_index_from_instance_name(c.name) for c in system.components}
    return execution, observer, index, variables


def _add_system(execution, system: System, variables: dict) -> dict[str, int]:
    """Add the components with their start values and the connections to ``execution``;
    returns the slave index by component name."""
    from libcosimpy.CosimSlave import CosimLocalSlave

    setter = dict(Real=execution.real_initial_value, Integer=execution.integer_initial_value,
                  Boolean=execution.boolean_initial_value, String=execution.string_initial_value)
    index = {}
    for comp in system.components:
        index[comp.name] = execution.add_local_slave(
            CosimLocalSlave(fmu_path=str(comp.fmu), instance_name=comp.name))
        for name, value in comp.parameters.items():
            v = variables[comp.name][name]
            setter[v.type](index[comp.name], v.valueReference, value)
    connect = dict(Real=execution.connect_real_variables, Integer=execution.connect_integer_variables,
                   Boolean=execution.connect_boolean_variables)
    for c in system.connections:
        src = variables[c.source[0]][c.source[1]]
        dst = variables[c.target[0]][c.target[1]]
        connect[src.type](index[c.source[0]], src.valueReference, index[c.target[0]], dst.valueReference)
    return index


def _steps(system: System, execution, observer, index, variables):
    """Step to the end or the first failure, recording t_k and the outputs after each
    step; returns (status, message, recorder)."""
    from libcosimpy._internal import get_last_error_message

    read = dict(Real=observer.last_real_values, Integer=observer.last_integer_values,
                Boolean=observer.last_boolean_values)
    kinds = [variables[comp][var].type for comp, var in system.outputs]
    recorder = Recorder({"time": "Real", **{f"{c}.{v}": k for (c, v), k in
                                            zip(system.outputs, kinds)}})
    status, message = "ok", ""
    try:
        for k in range(system.n_steps):
            if not execution.step(1):
                status = "failed"
                message = (f"libcosim failed in macro step {k} (t = {k * system.macro_step!r} "
                           f"s): {get_last_error_message()}")
                break
            row = recorder.next_row()
            row[0] = system.start_time + (k + 1) * system.macro_step
            row[1:] = [read[kind](index[comp], [variables[comp][var].valueReference])[0]
                       for (comp, var), kind in zip(system.outputs, kinds)]
            recorder.commit()
        recorder.flush()
    except RecordError as exc:
        status, message = "failed", str(exc)
    return status, message, recorder

"""Fixtures shared by the test folders."""
import os
import signal

import numpy as np
import pytest


@pytest.fixture
def interrupt_on_call(monkeypatch):
    """interrupt_on_call(module, name, n): the n-th call of ``module.name`` first sends this
    process SIGINT (as Ctrl-C would, while a run is under way), then runs as usual."""
    def install(module, name, n):
        original, calls = getattr(module, name), []

        def wrapped(*args):
            calls.append(1)
            if len(calls) == n:
                os.kill(os.getpid(), signal.SIGINT)
            return original(*args)

        monkeypatch.setattr(module, name, wrapped)
    return install


@pytest.fixture
def adapter():
    """adapter(slave_class, values={}) -> (stepper, u): the FMU's stepper adapter built in
    this process as exitInitializationMode builds it (make_stepper), at the slave's
    parameter defaults updated with ``values``, and its input vector at the input start
    values updated the same way (other keys of ``values`` are ignored)."""
    def build(slave_class, values=None):
        values = values or {}
        slave = slave_class(instance_name="adapter")
        params = {k: values.get(k, v) for k, v in slave._params.items()}
        u = [float(values.get(n, x)) for n, x in zip(slave._input_names, slave._u.tolist())]
        return slave.make_stepper(params), np.array(u)
    return build

"""Fixtures shared by the test folders."""
import os
import signal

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

"""Runs that stop cleanly on SIGINT / SIGTERM: the signal is noted, the run ends at its next
step boundary (a macro step of the master, a chunk of the monolithic solvers) and keeps
what it computed."""
from __future__ import annotations

import contextlib
import signal
import threading


@contextlib.contextmanager
def interruptible(flag: list):
    """SIGINT / SIGTERM append their name to ``flag`` (the loop stops before its next macro
    step; a second SIGINT raises KeyboardInterrupt); SIGXFSZ is ignored, so a file-size
    limit is a write error, not death.  Only in the main thread, where signals arrive."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        flag.append(signal.Signals(signum).name)
        signal.signal(signal.SIGINT, signal.default_int_handler)

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    old[signal.SIGXFSZ] = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    try:
        yield
    finally:
        for sig, previous in old.items():
            signal.signal(sig, previous)

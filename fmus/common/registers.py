"""Constant arrays as tuples inside the compiled loops, so that their values stay in
registers.

A loop that writes arrays (the state, the record) and reads its constants from an array
reloads every constant at every step: LLVM cannot prove that the writes leave the
constant array alone.  A numba tuple is a value, not memory: a loop that turns its
constant arrays into tuples once, before its first step, reads them from registers.  The
kernels index their constants as c[K] with K a module constant, which compiles for a
tuple as for an array, so one kernel serves both (the FMU steppers pass the arrays).

:func:`frozen` (c, n) is numba's ``to_fixed_tuple``: the tuple of c's first n values, n
a compile-time constant (a module global); compiled code only.  Measured on the
monolithic loops: bench/bench_chapter5.py and bench/bench_lumped.py, the loops with and
without it back to back (the commit that introduced it gives the numbers).
"""
from numba.np.unsafe.ndarray import to_fixed_tuple as frozen

__all__ = ["frozen"]

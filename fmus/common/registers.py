"""Constant arrays as tuples inside the compiled loops, so that their values stay in
registers.

A loop that writes arrays (the state, the record) and reads its constants from an array
reloads every constant at every step: LLVM cannot prove that the writes leave the
constant array alone.  A numba tuple is a value, not memory: a loop that turns its
constant arrays into tuples once, before its first step, reads them from registers.  The
kernels index their constants as c[K] with K a module constant, which compiles for a
tuple as for an array, so one kernel serves both (the FMU steppers pass the arrays).

:func:`frozen` (c, n) is numba's ``to_fixed_tuple``: the tuple of c's first n values, n
a compile-time constant (a module global); compiled code only.  The monolithic loops
with it against the same loops without it (bench/against.py, pinned, quiet machine):
the chapter-5 loop 1.04-1.06 times as fast, the lumped loops 1.03-1.09; the results are
the same to the bit.
"""
from numba.np.unsafe.ndarray import to_fixed_tuple as frozen

__all__ = ["frozen"]

"""How the kernels are compiled: numba's njit, cached on disk (cache=True: compiled once for this
machine and source, then loaded by any process from any working directory), without the
C-function wrapper that nothing here uses; an inner kernel, one only other kernels call, also
without the wrapper that makes it callable from Python. Each wrapper is compiled on the first run
(the two together were about 4 s of its 21 s) and none is used at run time; a caller loaded from
the cache holds its inner kernels' code, so an inner kernel never needs one."""

from __future__ import annotations

from numba import njit


def kernel(**options):
    """njit for a kernel Python calls: cached, no C-function wrapper; options as njit's (fastmath, inline...)."""
    return njit(cache=True, no_cfunc_wrapper=True, **options)


def inner_kernel(**options):
    """njit for a kernel only other kernels call: as kernel, and not callable from Python."""
    return njit(cache=True, no_cfunc_wrapper=True, no_cpython_wrapper=True, **options)

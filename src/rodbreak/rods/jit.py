"""How the kernels are compiled: numba's njit, cached on disk (cache=True: compiled once for this
machine and source, then loaded by any process from any working directory), without the
C-function wrapper that nothing here uses; an inner kernel, one only other kernels call, also
without the wrapper that makes it callable from Python. Each wrapper is compiled on the first run
(the two together were about 3 s of its 21 s) and none is used at run time; a caller loaded from
the cache holds its inner kernels' code, so an inner kernel never needs one. Called from Python,
an inner kernel raises a TypeError (it has no entry point to run there)."""

from __future__ import annotations

from numba import config, njit
from numba.core.registry import CPUDispatcher


class InnerKernel(CPUDispatcher):
    """A compiled kernel without a Python entry point: other kernels call it, Python may not."""

    def __call__(self, *args, **kwargs):
        raise TypeError(f"{self.py_func.__name__} is an inner kernel, compiled to be called only by other "
                        "kernels (rodbreak.rods.jit): call the kernel that calls it")


def kernel(**options):
    """njit for a kernel Python calls: cached, no C-function wrapper; options as njit's (fastmath, inline...)."""
    return njit(cache=True, no_cfunc_wrapper=True, **options)


def inner_kernel(**options):
    """njit for a kernel only other kernels call: as kernel, without the Python wrapper (InnerKernel)."""
    def compile_lazily(function):
        if config.DISABLE_JIT:  # NUMBA_DISABLE_JIT=1: plain Python, as njit gives it
            return function
        targetoptions = {"nopython": True, "boundscheck": None, "no_cfunc_wrapper": True,
                         "no_cpython_wrapper": True, **options}
        dispatcher = InnerKernel(py_func=function, locals={}, targetoptions=targetoptions)
        dispatcher.enable_caching()
        return dispatcher

    return compile_lazily

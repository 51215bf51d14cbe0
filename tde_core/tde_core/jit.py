"""Compiled kernels: the numeric core is plain Python over floats, compiled by numba.

`njit` compiles a function with numba (cached on disk beside the source, so a process loads it in
well under a second after the first compile) when numba is installed; without numba, or with
numba's own switch NUMBA_DISABLE_JIT=1, the very same source runs as plain Python, only slower.
There is one implementation either way: the in-process loop, the batch loop and the ROS nodes call
the same functions. `python_version(f)` is the uncompiled function, which also runs element-wise
on numpy arrays (the array API of `model` and `kinematics` uses it).
"""
from __future__ import annotations

try:
    import numba
except ImportError:  # pragma: no cover - numba is in requirements.txt
    numba = None

COMPILED = numba is not None and not numba.config.DISABLE_JIT


def njit(fn=None, *, parallel: bool = False):
    """numba.njit(cache=True) when available, else the function itself."""
    def wrap(f):
        if numba is None:
            return f
        return numba.njit(cache=True, parallel=parallel, error_model="numpy")(f)
    return wrap if fn is None else wrap(fn)


def python_version(f):
    """The plain-Python function behind a compiled one."""
    return getattr(f, "py_func", f)


prange = numba.prange if numba is not None else range

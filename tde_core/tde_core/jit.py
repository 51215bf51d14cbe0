"""Compiled kernels: the numeric core is plain Python over floats, compiled by numba.

`njit` compiles a function with numba (cached on disk, see `cache_dir`) when numba is installed;
without numba, or with numba's own switch NUMBA_DISABLE_JIT=1, the very same source runs as plain
Python, only slower. There is one implementation either way: the in-process loop, the batch loop
and the ROS nodes call the same functions. `uncompiled(f)` is the plain-Python function behind a
compiled one, which also runs element-wise on numpy arrays.

Names of compiled code:

- `<what>_kernel` is the compiled formula of one quantity over floats: it returns a float or the
  components of a vector or matrix as a tuple (`jacobian_kernel` -> (J11, J12, J21, J22)), or
  writes them into a small output array (`fuzzy_basis_kernel`). The array API function of the same
  quantity is the plain `<what>` (`kinematics.jacobian`, `model.mass_matrix`,
  `laws.sliding_surface`; for `circle_sample_kernel` the method `Circle.sample`); it evaluates
  `uncompiled(<what>_kernel)` on numpy arrays, or calls the kernel per element, so both give the
  numbers of one formula. A kernel that only other kernels need has no array twin
  (`length_jacobian_kernel`).
- Compiled code that fills arrays or moves state on in place is named for the step it takes
  (`tde_estimate`, `law_step`, `zoh_rk4`, `closed_loop_run`, `lowpass_sequence`, `circle_rows`);
  `<step>_batch` is the same step over a batch, spread over the cores. The pieces of one law step
  (`wrap_angle`, `joint_space_errors`, `sat_switching`, `adaptive_fuzzy_switching`, ...) are
  named for what they compute.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - numba is in requirements.txt
    numba = None

COMPILED = numba is not None and not numba.config.DISABLE_JIT

# What a kernel's arguments and results are: floats in compiled code, numpy arrays (element-wise)
# when the array API runs it uncompiled.
FloatOrArray = float | np.ndarray


def sources_digest() -> str:
    """A hash of every tde_core source file."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


def cache_dir() -> Path:
    """Where the compiled kernels are cached: one folder per version of the sources.

    numba checks only the file that defines a cached function, so a kernel that calls a changed
    formula in another file (law_step -> model.py) would load stale machine code. Keying the
    folder by a hash of all of tde_core's sources rules that out. The folder is in the package's
    __pycache__ when it is writable, else in ~/.cache/tde_core; a NUMBA_CACHE_DIR set by the user
    is kept as the parent."""
    name = f"numba-{sources_digest()}"
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"]) / f"tde_core-{name}"
    local = Path(__file__).resolve().parent / "__pycache__"
    try:
        local.mkdir(exist_ok=True)
        if os.access(local, os.W_OK):
            return local / name
    except OSError:
        pass
    return Path.home() / ".cache" / "tde_core" / name


if numba is not None:
    numba.config.CACHE_DIR = str(cache_dir())  # read when each cached function is decorated


def njit(fn: Callable | None = None, *, parallel: bool = False) -> Callable:
    """numba.njit(cache=True) when available, else the function itself. Used bare (`@njit`) or
    with options (`@njit(parallel=True)`, then it returns the decorator)."""

    def wrap(f: Callable) -> Callable:
        if numba is None:
            return f
        return numba.njit(cache=True, parallel=parallel, error_model="numpy")(f)

    return wrap if fn is None else wrap(fn)


def uncompiled(f: Callable) -> Callable:
    """The plain-Python function behind a compiled one (numba's `py_func`; `f` itself when numba is
    absent): the same source, run by the interpreter, so it also takes numpy arrays and evaluates
    a `_kernel` formula element-wise on them."""
    return getattr(f, "py_func", f)


prange = numba.prange if numba is not None else range

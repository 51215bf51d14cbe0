"""Compiled kernels: the numeric core is plain Python over floats, compiled by numba.

`njit` compiles a function with numba (cached on disk, see `cache_dir`, so a process loads it in
well under a second after the first compile) when numba is installed; without numba, or with
numba's own switch NUMBA_DISABLE_JIT=1, the very same source runs as plain Python, only slower.
There is one implementation either way: the in-process loop, the batch loop and the ROS nodes call
the same functions. `python_version(f)` is the uncompiled function, which also runs element-wise
on numpy arrays (the array API of `model` and `kinematics`, and `trajectory.Circle.sample`, use it).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

try:
    import numba
except ImportError:  # pragma: no cover - numba is in requirements.txt
    numba = None

COMPILED = numba is not None and not numba.config.DISABLE_JIT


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

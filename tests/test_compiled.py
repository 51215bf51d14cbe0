"""The compiled kernels are the plain Python source compiled: run uncompiled (numba's
NUMBA_DISABLE_JIT=1) they give the same numbers."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from ros_helpers import program
from tde_core import jit
from tde_core.closed_loop import simulate
from tde_core.scenarios import Scenario

RUNS = (("joint_ntsm", "2"), ("task_ntsm", "1"), ("afntsm", "3"))


def test_numba_is_compiling_here():
    assert jit.COMPILED, "numba is missing or disabled: the kernels run as plain Python (slow)"


@pytest.mark.skipif(not jit.COMPILED, reason="needs numba")
def test_uncompiled_source_gives_the_compiled_numbers():
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    res = subprocess.run(
        program("law_numbers", *(f"{v}:{c}" for v, c in RUNS)), env=env, capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0, res.stderr
    plain = json.loads(res.stdout)
    assert plain["compiled"] is False
    for variant, case in RUNS:
        log = simulate(variant, Scenario(case, seed=3), 0.2)
        for key, ours in (("tau", log.tau), ("theta", log.theta), ("s", log.internals["s"])):
            np.testing.assert_allclose(
                np.array(plain[variant][key]), ours, rtol=1e-12, atol=1e-12, err_msg=f"{variant} {key}"
            )


def test_cache_folder_follows_every_source_file(tmp_path):
    """numba re-checks only the file that defines a cached kernel; the cache folder is keyed by all
    of tde_core's sources, so editing model.py cannot leave a stale law_step behind."""
    import shutil
    from pathlib import Path

    shutil.copytree(Path(jit.__file__).parent, tmp_path / "tde_core", ignore=shutil.ignore_patterns("__pycache__"))
    code = "import sys; sys.path.insert(0, sys.argv[1]); from tde_core import jit; print(jit.cache_dir())"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}

    def folder():
        res = subprocess.run(
            [sys.executable, "-c", code, str(tmp_path)], env=env, capture_output=True, text=True, timeout=120
        )
        assert res.returncode == 0, res.stderr
        return res.stdout.strip()

    before = folder()
    assert str(tmp_path) in before and "numba-" in before
    model = tmp_path / "tde_core" / "model.py"
    model.write_text(model.read_text() + "\n# an edit\n")
    assert folder() != before


@pytest.mark.skipif(not jit.COMPILED, reason="needs numba")
def test_precompile_fills_the_cache_that_the_loops_load(tmp_path):
    """`make setup` compiles the kernels once (tde_core.precompile): its `arms` part leaves the
    n-joint loop's and the law's machine code in the cache of this version of the sources."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    res = subprocess.run(
        [sys.executable, "-m", "tde_core.precompile", "arms"], env=env, capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0 and "tde_core.precompile: arms in " in res.stdout, res.stderr
    (folder,) = tmp_path.iterdir()
    assert folder.name == f"tde_core-numba-{jit.sources_digest()}"
    indexes = {p.name.split("-")[0] for p in folder.rglob("*.nbi")}
    assert {"arms.arm_loop_step", "law.law_step"} <= indexes, sorted(indexes)


# where a process that imports tde_core as this one does finds the machine code of two kernels,
# and when each was first compiled: {name: [folder, oldest mtime or None]}
FIRST_COMPILED = """
import json
from pathlib import Path
from tde_core.arms import arm_loop_step
from tde_core.laws.law import law_step
out = {}
for kernel in (law_step, arm_loop_step):
    folder = Path(kernel._cache._cache_path)
    files = list(folder.glob(f"*.{kernel.py_func.__qualname__}-*.nbc"))  # <module>.<name>-<line>.py311.<k>.nbc
    out[kernel.py_func.__qualname__] = [str(folder), min((f.stat().st_mtime for f in files), default=None)]
print(json.dumps(out))
"""


@pytest.mark.skipif(not jit.COMPILED, reason="needs numba")
@pytest.mark.parametrize("importing", ["from the workspace", "from the editable install"])
def test_make_setup_compiled_the_kernels_where_each_import_path_loads_them(importing):
    """numba files a kernel's machine code under the path its module was imported from. The
    nodes, the demo and the tests (this process) import tde_core from the workspace
    (ros2_ws/build), `.venv/bin/tde-experiment` from the editable install: the same files by two
    paths. The law's and the n-joint loop's machine code must be in each path's cache since `make
    setup` ran the precompile (its stamp), not compiled by the first node or test that needed it."""
    from pathlib import Path

    stamp = Path(__file__).resolve().parents[1] / ".venv" / ".stamps" / "kernels"
    if not stamp.exists():
        pytest.skip("make setup has not compiled the kernels here")
    env = dict(os.environ)
    if importing == "from the editable install":
        env.pop("PYTHONPATH", None)
    elif "ros2_ws/build/tde_core" not in env.get("PYTHONPATH", ""):
        pytest.skip("not run with the workspace's PYTHONPATH (make test, make env)")
    res = subprocess.run([sys.executable, "-c", FIRST_COMPILED], env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    for name, (folder, oldest) in json.loads(res.stdout).items():
        assert oldest is not None, f"{name}: no machine code in {folder}"
        assert oldest <= stamp.stat().st_mtime, f"{name}: first compiled after make setup, in {folder}"


def test_precompile_names_an_unknown_part():
    res = subprocess.run([sys.executable, "-m", "tde_core.precompile", "armz"], capture_output=True, text=True)
    assert res.returncode == 2 and res.stderr == "tde_core.precompile: unknown part(s) armz; valid: planar, arms\n"

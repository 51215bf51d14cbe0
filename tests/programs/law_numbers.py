"""Print, as JSON, whether the kernels are compiled ("compiled": jit.COMPILED) and, for each
VARIANT:CASE, the torques, angles and sliding variables of 0.2 s of the in-process loop with seed 3:
{"compiled": bool, variant: {"tau", "theta", "s"}} (tests/test_compiled.py runs it with
NUMBA_DISABLE_JIT=1).

    python law_numbers.py VARIANT:CASE...
"""

import json
import sys


def main():
    from tde_core import jit
    from tde_core.closed_loop import simulate
    from tde_core.scenarios import Scenario

    out = {"compiled": jit.COMPILED}
    for run in sys.argv[1:]:
        variant, case = run.split(":")
        log = simulate(variant, Scenario(case, seed=3), 0.2)
        out[variant] = {"tau": log.tau.tolist(), "theta": log.theta.tolist(), "s": log.internals["s"].tolist()}
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()

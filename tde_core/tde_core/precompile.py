"""Compile the kernels into numba's cache (jit.cache_dir) before anything needs them:
``python -m tde_core.precompile [planar] [arms]``.

A process that finds a kernel missing from the cache compiles it itself (~24 s for the planar
loop's kernels, ~8 s more for the arms'), and processes started at once each compile the same
kernels: the simulator and the controller of a graph, two test workers. `make setup` runs the
two parts below in two processes at once, once per version of the sources; afterwards every
process loads the machine code in well under a second. numba files the machine code under the
path a kernel's module was imported from, so the cache serves processes that import tde_core as
this one did: `make setup` runs both parts with the workspace's PYTHONPATH (ros2_ws/build: the
nodes, the demo, the tests, `make env`) and both without it (the editable install in .venv:
`.venv/bin/tde-experiment`). What is not reached here still compiles where it is first called,
as it would without this.

- planar: the in-process loop (simulate, a batch of two), the simulator's plant and the
  controller's law for the paper's arm, every variant, case and reading;
- arms: the n-joint loop (simulate_arm) and the controller's law on an arm (ArmEstimate).
"""

from __future__ import annotations

import sys
import time

PARTS = ("planar", "arms")
SHORT_S = 0.01  # seconds of each loop: a few steps reach every kernel of it


def planar() -> None:
    from .closed_loop import simulate, simulate_batch
    from .controller import TDEController
    from .laws import VARIANTS, default_params
    from .model import ArmModel
    from .plant import Plant
    from .scenarios import READINGS, Scenario, make_scenario
    from .trajectory import circle

    for variant in VARIANTS:
        for case in ("nominal", "1", "2", "3"):
            for reading in READINGS:
                scenario = make_scenario(case, reading)
                simulate(variant, scenario, SHORT_S)
                TDEController(
                    variant,
                    default_params(variant),
                    trajectory=circle(),
                    estimated_lengths=scenario.estimated_lengths(),
                ).warm_up()
                Plant(ArmModel(), scenario).warm_up()
    simulate_batch("afntsm", [Scenario("1", seed=0), Scenario("1", seed=1)], SHORT_S)


def arms() -> None:
    from .arms import ArmEstimate, arm_scenario, simulate_arm
    from .controller import TDEController
    from .laws import VARIANTS

    for variant in VARIANTS:
        for case in ("nominal", "1", "2", "3"):
            simulate_arm("panda", variant, arm_scenario("panda", case), SHORT_S)
            arm = ArmEstimate("panda", arm_scenario("panda", case))
            TDEController(variant, {"period": 0.001, **arm.law_params(variant, None)}, arm=arm).warm_up()


def main(argv: list[str] | None = None) -> int:
    parts = list(sys.argv[1:] if argv is None else argv) or list(PARTS)
    unknown = [p for p in parts if p not in PARTS]
    if unknown:
        print(f"tde_core.precompile: unknown part(s) {', '.join(unknown)}; valid: {', '.join(PARTS)}", file=sys.stderr)
        return 2
    for part in parts:
        start = time.monotonic()
        globals()[part]()
        print(f"tde_core.precompile: {part} in {time.monotonic() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

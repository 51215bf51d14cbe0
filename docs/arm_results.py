"""The results table of docs/arms.md: the three laws on planar3, ur5e and panda in the three cases,
on MuJoCo (tde_core.experiment.run_arm_comparison, seed 0, 20 s, window [10, 20] s).

    python docs/arm_results.py [--check]

writes the table between the markers `<!-- table:arm_results -->` and `<!-- /table -->` of
docs/arms.md (about a minute); `--check` says whether the file holds what a run gives now.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ARMS_MD = Path(__file__).resolve().parent / "arms.md"
MARKED = re.compile(r"(<!-- table:arm_results -->\n)(.*?)(<!-- /table -->)", re.S)
ROBOTS = ("planar3", "ur5e", "panda")
CASES = ("1", "2", "3")


def table() -> str:
    from tde_core.arms import arm_scenario
    from tde_core.experiment import run_arm_comparison
    from tde_core.laws import VARIANTS

    rows = [
        "| arm | case | law | MAX [mm] | RMS [mm] | torque RMS [N m] | chattering [N m/s] |",
        "|---|---|---|---:|---:|---:|---:|",
    ]
    for robot in ROBOTS:
        for case in CASES:
            runs = [(v, v, None) for v in VARIANTS]
            if case == "3":  # the noisy pose differenced, or dx = J_hat dtheta
                runs += [(f"{v}, jacobian dx", v, {"velocity_source": "jacobian"}) for v in ("task_ntsm", "afntsm")]
            for label, v, params in runs:
                try:
                    _, metrics = run_arm_comparison(
                        robot, arm_scenario(robot, case), [v], 20.0, (10.0, 20.0), law_params={v: params}
                    )
                except FloatingPointError as exc:
                    rows.append(f"| {robot} | {case} | {label} | diverged: {exc} | | | |")
                    continue
                m = metrics[v]
                joints = sorted(int(k.rsplit("_", 1)[1]) for k in m if k.startswith("tau_rms_"))
                tau_rms = sum(m[f"tau_rms_{j}"] ** 2 for j in joints) ** 0.5
                chatter = sum(m[f"chattering_per_s_{j}"] for j in joints)
                rows.append(
                    f"| {robot} | {case} | {label} | {m['max'] * 1e3:.3f} | {m['rms'] * 1e3:.3f} | {tau_rms:.2f} | "
                    f"{chatter:.0f} |"
                )
    return "\n".join(rows) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    text = ARMS_MD.read_text()
    if not MARKED.search(text):
        print(f"{ARMS_MD} has no <!-- table:arm_results --> ... <!-- /table --> markers", file=sys.stderr)
        return 2
    new = MARKED.sub(lambda m: m.group(1) + table() + m.group(3), text)
    if args.check:
        if new != text:
            print(f"{ARMS_MD}'s results differ from a run now: run python docs/arm_results.py", file=sys.stderr)
            return 1
        return 0
    ARMS_MD.write_text(new)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

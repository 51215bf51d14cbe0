"""tde-demo (`make demo`): the paper's case 1 over the ROS graph.

Runs simulator, controller and recorder in lock-step for the three
controllers on case 1 (20 s each), records three bags under bags/, scores
them side by side, prints the MAX/RMS table with the ratios beside the
paper's, and writes the report with figures. Exits 1 when a run fails or a bag is PARTIAL.
"""

from __future__ import annotations

import argparse
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from tde_analysis.progress import ProgressLine
from tde_analysis.score import format_table, score_bag, write_report
from tde_core.laws import VARIANTS
from tde_msgs_bridge.ros_env import domain_id_problem

from .graph import REPO_ROOT, hung_teardown_notes, run_graph, workspace_env


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tde-demo", description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default="1")
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--out", help="folder for the bags and the report (default bags/demo_<UTC time>)")
    args = ap.parse_args(argv)
    problem = domain_id_problem(workspace_env())
    if problem:
        ap.error(problem)
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    out = Path(args.out or REPO_ROOT / "bags" / f"demo_{stamp}").absolute()
    out.mkdir(parents=True, exist_ok=False)
    t_start = time.monotonic()
    bags = []
    for i, variant in enumerate(VARIANTS, 1):
        t0 = time.monotonic()
        label = f"[{i}/{len(VARIANTS)}] {variant:<10} case {args.case}, {args.duration:g} s lock-step"
        bar = ProgressLine(label)

        def show(fraction, bar=bar, t0=t0):
            bar.update(fraction, f"{time.monotonic() - t0:5.1f} s")

        show(0.0)
        try:
            res = run_graph(
                variant, args.case, args.duration, out / variant, log_dir=out / "logs" / variant, progress=show
            )
        except ValueError as exc:  # a full disk for the logs, before the run starts
            bar.close()
            print(f"tde-demo: {exc}", file=sys.stderr)
            return 2
        bad = {n: c for n, c in res["returncodes"].items() if c != 0}
        if not (bad or res["interrupted"]):
            show(1.0)  # a failed run is never shown as done
        bar.close()
        for note in hung_teardown_notes(res):
            print(f"tde-demo: {variant}: {note}", file=sys.stderr)
        if bad or res["interrupted"]:
            print(
                f"tde-demo: {variant} run failed {bad or res['interrupted']}; logs in {out / 'logs' / variant}",
                file=sys.stderr,
            )
            return 1
        bags.append(out / variant)
    print("scoring ...", file=sys.stderr, flush=True)
    scores = [score_bag(b) for b in bags]
    write_report(scores, out / "report")
    print()
    print(format_table(scores))
    print()
    print(f"bags:   {', '.join(str(b) for b in bags)}")
    print(f"report: {out / 'report' / 'report.md'} (figures beside it)")
    print(f"({time.monotonic() - t_start:.0f} s)", file=sys.stderr)
    partial = [s["bag"] for s in scores if s["partial"]]
    if partial:  # a demo whose bags are incomplete has not shown what it claims
        print(f"tde-demo: PARTIAL bag(s) {', '.join(partial)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

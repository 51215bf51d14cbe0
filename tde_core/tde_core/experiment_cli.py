"""tde-experiment: the paper's comparison in-process (no ROS), as a table, JSON and figures."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

from tde_description import ROBOTS

from .experiment import log_as_run, run_arm_comparison, run_comparison
from .laws import VARIANTS
from .metrics import default_window, paper_ratio_rows
from .scenarios import CASES, DEFAULT_READING, READINGS, make_scenario
from .validation import require_positive

ENGINES = ("native", "mujoco")
MAX_DURATION_S = 3600.0  # an hour simulated: its logs (3.6 million steps a variant) fit in memory


def _variants(text: str):
    out = [v.strip() for v in text.split(",") if v.strip()]
    bad = [v for v in out if v not in VARIANTS]
    if bad or not out:
        raise argparse.ArgumentTypeError(
            f"unknown variant(s) {', '.join(bad) or '(none)'}; valid: {', '.join(VARIANTS)}"
        )
    return out


def format_arm_table(metrics: Mapping[str, Mapping], robot: str, case: str) -> str:
    """An n-joint arm's comparison: MAX and RMS of ||x_d - x||, torque RMS over the joints and
    the chattering index (the torque's total variation per second), summed over the joints."""
    m0 = metrics[next(iter(metrics))]
    lines = [
        f"{robot} on MuJoCo, case {case}, window {m0['window']} s",
        f"{'variant':<12} {'MAX [mm]':>10} {'RMS [mm]':>10} {'tau RMS [N m]':>14} {'chatter [N m/s]':>16}",
    ]
    for v, m in metrics.items():
        joints = sorted(int(k.rsplit("_", 1)[1]) for k in m if k.startswith("tau_rms_"))
        tau_rms = sum(m[f"tau_rms_{j}"] ** 2 for j in joints) ** 0.5
        chatter = sum(m[f"chattering_per_s_{j}"] for j in joints)
        lines.append(f"{v:<12} {m['max'] * 1e3:10.3f} {m['rms'] * 1e3:10.3f} {tau_rms:14.3f} {chatter:16.1f}")
    lines.append("tau RMS: the root of the sum over the joints of each joint's RMS squared; chatter: the sum over")
    lines.append("the joints of the torque's total variation per second of the window")
    return "\n".join(lines)


def format_table(metrics: Mapping[str, Mapping], case: str, reading: str, cumulative: bool = False) -> str:
    """The comparison as a text table, with afntsm's ratios to the others beside the paper's."""
    lines = [
        f"case {case} (reading {reading}{', cumulative' if cumulative else ''}), "
        f"window {metrics[next(iter(metrics))]['window']} s",
        f"{'variant':<12} {'MAX [m]':>12} {'RMS [m]':>12} {'conv. [s]':>10}",
    ]
    for v, m in metrics.items():
        conv = "-" if m["convergence_time"] is None else f"{m['convergence_time']:.2f}"
        lines.append(f"{v:<12} {m['max']:12.6f} {m['rms']:12.6f} {conv:>10}")
    m = next(iter(metrics.values()))
    lines.append(
        f"conv.: the time after which ||x_d - x|| stays below {m['convergence_threshold'] * 1e3:g} mm to the "
        f"end, for at least {m['convergence_hold_s']:g} s ('-': it does not)"
    )
    rows = paper_ratio_rows(metrics, case)
    if rows:
        lines.append("")
        lines.append(f"{'afntsm /':<8} {'joint_ntsm':>11} {'task_ntsm':>10}   {'paper':>16}")
        for key, rj, rt, paper in rows:
            ptxt = f"{paper[0] * 100:.1f} % {paper[1] * 100:.1f} %" if paper else "(not given)"
            lines.append(f"{key.upper():<8} {rj * 100:10.1f} % {rt * 100:8.1f} %   {ptxt:>16}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="tde-experiment", description=__doc__)
    ap.add_argument(
        "--robot",
        choices=ROBOTS,
        default="planar2",
        help="the arm (tde_description): planar2 is the paper's; the others run on MuJoCo (default: %(default)s)",
    )
    ap.add_argument(
        "--engine",
        choices=ENGINES,
        default=None,
        help="the physics: native (the paper's closed-form model, planar2 only) or mujoco "
        "(default: native for planar2, mujoco for the others)",
    )
    ap.add_argument("--case", choices=CASES, default="1")
    ap.add_argument(
        "--reading",
        choices=READINGS,
        default=None,
        help=f"planar2 on native: case 1 (and 2, 3 with --cumulative): whose link lengths vary (default: "
        f"{DEFAULT_READING}); on MuJoCo the estimate's vary",
    )
    ap.add_argument(
        "--cumulative",
        action="store_true",
        help="cases 2 and 3 build on the case before: case 2 adds its disturbance to case 1's "
        "kinematic uncertainty, case 3 its noise to that (paper 4.2.3)",
    )
    ap.add_argument("--variants", type=_variants, default=list(VARIANTS))
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--window",
        type=float,
        nargs=2,
        default=None,
        metavar=("T0", "T1"),
        help="scoring window [s] (default: the second period, 10 20)",
    )
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--plots", metavar="DIR")
    args = ap.parse_args(argv)
    engine = args.engine or ("native" if args.robot == "planar2" else "mujoco")
    if engine == "native" and args.robot != "planar2":
        ap.error(
            f"--engine native is the paper's 2-link model: use --robot planar2, or --engine mujoco for {args.robot}"
        )
    if engine == "mujoco" and (args.reading is not None or args.cumulative):
        ap.error(
            "--reading and --cumulative are the paper's readings on the native planar2 model; on MuJoCo the "
            "estimate's link lengths vary (case 1) and the cases stand alone"
        )
    try:
        require_positive("--duration", args.duration, MAX_DURATION_S)
    except ValueError as exc:
        ap.error(str(exc))
    reading = args.reading or DEFAULT_READING
    window = tuple(args.window) if args.window else default_window(args.duration)[0]
    if args.window and not 0.0 <= window[0] < window[1] <= args.duration:
        ap.error(
            f"--window T0 T1 must have 0 <= T0 < T1 <= --duration ({args.duration} s); got {window[0]} {window[1]}"
        )
    problem = _output_problem(args.json, args.plots)
    if problem:
        ap.error(problem)
    try:
        if engine == "native":
            scenario = make_scenario(args.case, reading, args.seed, cumulative=args.cumulative)
        else:
            from .arms import arm_scenario

            scenario = arm_scenario(args.robot, args.case, args.seed)
    except ValueError as exc:
        ap.error(str(exc))
    t0 = time.perf_counter()

    def progress(v):
        print(f"running {v} ({args.duration:g} s simulated) ...", file=sys.stderr, flush=True)

    # A variant that stops (a law's ValueError) or diverges does not take the others' results
    # with it: it is named, and the exit code is 1.
    stopped = {}
    if engine == "native":
        logs, metrics = run_comparison(
            scenario, args.variants, args.duration, window, progress=progress, stopped=stopped
        )
    else:
        logs, metrics = run_arm_comparison(
            args.robot, scenario, args.variants, args.duration, window, progress=progress, stopped=stopped
        )
    for v, why in stopped.items():
        print(f"tde-experiment: {v}: {why}", file=sys.stderr)
    if not metrics:
        return 1
    if engine == "native":
        print(format_table(metrics, args.case, reading, args.cumulative))
    else:
        print(format_arm_table(metrics, args.robot, args.case))
    for v, why in stopped.items():
        print(f"{v:<12} no result: {why}")
    print(f"({time.perf_counter() - t0:.1f} s wall)", file=sys.stderr)
    failed = bool(stopped)
    if args.json:
        doc = {
            "robot": args.robot,
            "engine": engine,
            "case": args.case,
            "reading": reading if engine == "native" else "estimate",
            "cumulative": args.cumulative,
            "seed": args.seed,
            "duration": args.duration,
            "window": list(window),
            "results": metrics,
            "no_result": stopped,
            "ratios": {
                key: {"afntsm/joint_ntsm": rj, "afntsm/task_ntsm": rt, "paper": paper}
                for key, rj, rt, paper in (paper_ratio_rows(metrics, args.case) if engine == "native" else [])
            },
        }
        try:
            with open(args.json, "w") as f:
                json.dump(doc, f, indent=2)
        except OSError as exc:  # a full disk, say: the figures still go out
            print(f"tde-experiment: cannot write {args.json}: {exc.strerror or exc}", file=sys.stderr)
            failed = True
    if args.plots:
        from .figures import scenario_text, write_figures

        title = scenario_text([args.case], [reading], [args.seed], "cumulative" if args.cumulative else "")
        if engine == "mujoco":
            title = f"{args.robot} on MuJoCo, {title}"
        try:
            paths = write_figures(
                {v: dict(log_as_run(l), variant=v) for v, l in logs.items()},
                metrics,
                args.plots,
                title,
                paper_ratio_rows(metrics, args.case),
            )
            print(f"figures: {', '.join(sorted(paths.values()))}", file=sys.stderr)
        except OSError as exc:
            print(f"tde-experiment: cannot write the figures to {args.plots}: {exc.strerror or exc}", file=sys.stderr)
            failed = True
    return 1 if failed else 0


def _output_problem(json_path: str | None, plots: str | None) -> str | None:
    """Why the outputs cannot be written, checked before the run (the run's work is not lost to
    a typo): the JSON file's directory must exist and the file must not be a directory; the
    figures' directory is made now (with its parents) unless a file is in the way."""
    if json_path:
        target = Path(json_path)
        if target.is_dir():
            return f"--json {json_path}: a directory; give a file name"
        if not target.absolute().parent.is_dir():
            return f"--json {json_path}: no directory {target.absolute().parent}"
    if plots:
        try:
            Path(plots).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return f"--plots {plots}: cannot make the directory: {exc.strerror or exc}"
    return None


if __name__ == "__main__":
    raise SystemExit(main())

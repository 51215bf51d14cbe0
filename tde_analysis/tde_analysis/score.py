"""tde-score: score recorded runs offline (rosbag2 MCAP bags, read with rosbags).

For each bag: MAX, RMS, mean, median, std, min of ||x_d - x|| over the window
(default: the second period of the reference, t in [10, 20] s), per-axis
errors, convergence time (below the threshold to the end, for at least --hold s),
torque RMS and peak, and the chattering index (total variation of the torque, N m, and per second
of the window, N m/s). x is /sim/ee_pose_true when the bag has it, else
/ee_pose (a real arm), and the output says which. Several bags: a side-by-side
table with the ratio of each to each other, and the paper's ratios where the
bags are the three controllers on case 1 or 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from tde_core.metrics import (
    DEFAULT_HOLD_S,
    UNITS,
    axis_metrics,
    default_window,
    paper_ratio_rows,
    torque_metrics,
    tracking_metrics,
)
from tde_msgs_bridge import contract as c

from .bag import gc_paused
from .bag_run import DEFAULT_MAX_AGE_S, json_docs, load_run, max_age_ns, read_run_rows, stamps_ns
from .progress import ProgressLine


def default_workers() -> int:
    """Processes that decode one bag: one per CPU, at most 4."""
    return min(os.cpu_count() or 1, 4)


def _span(stamps) -> str:
    return f"{stamps.min() / 1e9:.6f} to {stamps.max() / 1e9:.6f} s"


def _no_sample_error(path, msgs, x_topic, max_age_s) -> ValueError:
    """No reference was joined: say which stamps did not meet (a tracker on another clock, say)."""
    return ValueError(
        f"{path}: no complete sample: no reference has a position on {x_topic} stamped at "
        f"it or up to max_age_s = {max_age_s} s before it (references stamped "
        f"{_span(stamps_ns(msgs[c.REFERENCE]))}, positions {_span(stamps_ns(msgs[x_topic]))})"
    )


# the controller's counters a report shows: answered states, and what went wrong
REPORTED_COUNTS = (
    "updates",
    "clamped",
    "bad_input",
    "safe_commands",
    "watchdog",
    "faults",
    "restarts",
    "unmatched",
    "torque_fallbacks",
)
SIMULATOR_TOPICS = (c.JOINT_STATES, c.EE_POSE, c.EE_POSE_TRUE, c.CLOCK)  # the simulator's own: counted exactly


def simulator_status_check(status, counts) -> tuple[list, list]:
    """(why the run is PARTIAL, notes) from the /sim/status documents `status` and the bag's message
    `counts`. No /sim/status message at all is no simulator (a real arm; our recorder registers every
    contract topic, so its bag of a real arm has the topic with no message): a note, not PARTIAL.

    The run's end is its simulator's word only: a final status counts when it carries the run id
    of the bag's first status and the message counts (contract.final_status_problem); any other is
    ignored, with a note. The simulator's own topics must then hold exactly the counts it reports
    (fewer: messages lost; more: another publisher)."""
    if not counts.get(c.SIM_STATUS):
        return [], [
            "no simulator status: the bag has no /sim/status message (no simulator), so the "
            "message counts are not checked"
        ]
    run_id = status[0].get("run_id") if status else None
    finals = [s for s in status if s.get("state") in c.FINAL_STATES]
    problems = [c.final_status_problem(s, run_id) for s in finals]
    final = next((s for s, p in zip(finals, problems) if p is None), None)
    notes = [f"ignored a final /sim/status ({s.get('state')}): {p}" for s, p in zip(finals, problems) if p]
    if final is None:
        return [
            "no final simulator status (run not finished when recording stopped)"
            + (f"; {len(notes)} other final status(es) ignored" if notes else "")
        ], notes
    reasons = []
    if final.get("state") != "finished":
        reasons.append(f"simulator ended with {final.get('state')}: {final.get('reason', '')}".strip())
    wrong = {
        t: (counts[t], n)
        for t, n in final["published"].items()
        if t in SIMULATOR_TOPICS and t in counts and counts[t] != n
    }
    if wrong:
        reasons.append(
            "message counts differ from the simulator's (in the bag/published): "
            + ", ".join(f"{t} {got}/{n}" for t, (got, n) in wrong.items())
        )
    return reasons, notes


def _time_origin_notes(t0_ns) -> list:
    if not t0_ns:
        return []
    return [
        f"t is measured from the stamp {t0_ns / 1e9:.6f} s (the controller's recorded time origin, or "
        f"the first reference's wall-clock stamp)"
    ]


def _scenario(status) -> dict:
    """The scenario of the run's first "running" /sim/status ({} for a simulator that sends none)."""
    running = next((s for s in status if s.get("state") == "running"), None)
    doc = running.get("scenario") if running else None
    return doc if isinstance(doc, dict) else {}


def score_bag(
    path,
    window=None,
    threshold: float = 1e-3,
    switching: bool = True,
    workers: int | None = None,
    max_age_s: float = DEFAULT_MAX_AGE_S,
    hold_s: float = DEFAULT_HOLD_S,
) -> dict:
    """Metrics of one bag (ValueError if it is no bag or lacks the needed topics). Only the topics
    scoring needs are decoded (a cut-short bag, read front to back, is decoded whole), by `workers`
    processes (default_workers()); `switching=False` also skips /tde/diagnostics (the
    switching-term figure), the largest of them. A reference is joined to the latest position
    stamped at most `max_age_s` before it (bag_run.load_run)."""
    max_age_ns(max_age_s)  # validated before the bag is read
    workers = default_workers() if workers is None else int(workers)
    with gc_paused():
        contents = read_run_rows(path, switching, joints=False, workers=workers)
        run = load_run(path, contents, max_age_s)
        if run.t.size == 0:
            raise _no_sample_error(path, contents.messages, run.x_source, max_age_s)
        status = json_docs(contents.messages.get(c.SIM_STATUS))
        config = json_docs(contents.messages.get(c.CONTROLLER_CONFIG))
        reported = [counts for _, counts in contents.messages.get(c.HEALTH, []) if counts]
        controller_counts = reported[-1] if reported else None
        partial, partial_reason = contents.partial, contents.reason
        del contents  # the decoded messages: freed here, before the collector runs again
    reasons, notes = simulator_status_check(status, run.counts)
    if partial:
        reasons.insert(0, partial_reason)
    notes += _time_origin_notes(run.t0_ns)
    if window is None:
        window, window_note = default_window(float(run.t[-1]))
    else:
        window, window_note = tuple(window), "given"
    metrics = tracking_metrics(run.t, run.error_norm, window, threshold, hold_s)
    metrics.update(axis_metrics(run.t, run.x_d, run.x, window))
    metrics.update(torque_metrics(run.t, run.tau, window))
    cfg = config[-1] if config else {}

    scenario = _scenario(status)

    def text(key, doc=cfg):  # a recorded name, as text (odd JSON values are no names)
        value = doc.get(key)
        return str(value) if isinstance(value, (str, int)) and not isinstance(value, bool) else None

    return {
        "bag": str(Path(path)),
        "label": text("variant") or Path(path).name,
        "variant": text("variant"),
        "robot": text("robot") or "planar2",  # bags before the robot was recorded ran planar2
        "case": text("case"),
        "reading": text("reading"),
        "seed": text("seed", scenario),
        "simulator": bool(run.counts.get(c.SIM_STATUS)),
        "params": cfg.get("params") if isinstance(cfg.get("params"), dict) else None,
        "x_source": run.x_source,
        "partial": bool(reasons),
        "partial_reasons": reasons,
        "window_note": window_note,
        "notes": notes,
        "t0_ns": run.t0_ns,
        "max_age_s": float(max_age_s),
        "t_end": float(run.t[-1]),
        "samples_total": int(run.t.size),
        "metrics": metrics,
        "tau_source": run.tau_source,
        "tau_paired": run.tau_paired,
        "controller_counts": controller_counts,
        "_run": run,
    }


def format_table(scores) -> str:
    lines = []
    w = max(12, *(len(s["label"]) for s in scores))
    lines.append(
        f"{'run':<{w}} {'MAX [m]':>11} {'RMS [m]':>11} {'mean [m]':>11} {'conv [s]':>8} "
        f"{'tau rms 1/2 [N m]':>18} {'chatter 1/2 [N m/s]':>19}  x from"
    )
    for s in scores:
        m = s["metrics"]
        conv = "-" if m["convergence_time"] is None else f"{m['convergence_time']:.2f}"
        flag = "  PARTIAL" if s["partial"] else ""
        lines.append(
            f"{s['label']:<{w}} {m['max']:11.6f} {m['rms']:11.6f} {m['mean']:11.6f} {conv:>8} "
            f"{m['tau_rms_1']:9.2f}/{m['tau_rms_2']:<8.2f} {m['chattering_per_s_1']:9.0f}/"
            f"{m['chattering_per_s_2']:<9.0f}  {s['x_source']}{flag}"
        )
    m = scores[0]["metrics"]
    lines.append(
        f"conv: the time after which ||x_d - x|| stays below {m['convergence_threshold'] * 1e3:g} mm to "
        f"the end, for at least {m['convergence_hold_s']:g} s ('-': it does not); chatter: total "
        f"variation of each joint's torque per second of the window {m['window']} s"
    )
    if len(scores) > 1:
        for key in ("max", "rms"):
            lines.append("")
            lines.append(f"{key.upper()} ratio row/column " + " ".join(f"{s['label']:>{w}}" for s in scores))
            for a in scores:
                cells = " ".join(f"{a['metrics'][key] / b['metrics'][key] * 100:>{w - 1}.1f}%" for b in scores)
                lines.append(f"{a['label']:<{len('MAX ratio row/column')}} {cells}")
    paper = paper_comparison(scores)
    if paper:
        lines.append("")
        lines.append(f"case {paper['case']}: afntsm / joint_ntsm, afntsm / task_ntsm (paper)")
        for key, (rj, rt, pj, pt) in paper["rows"].items():
            lines.append(
                f"  {key.upper()}: {rj * 100:.1f} %, {rt * 100:.1f} %   (paper {pj * 100:.1f} %, {pt * 100:.1f} %)"
            )
    for s in scores:
        if s["partial"]:
            lines.append(f"PARTIAL {s['bag']}: " + "; ".join(s["partial_reasons"]))
        if s["window_note"] != "the second period":
            lines.append(f"window of {s['label']}: {s['window_note']}")
        lines += [f"{s['label']}: {note}" for note in s["notes"]]
        how = (
            "paired by stamp (/tde/command_stamped)"
            if s["tau_source"] == c.COMMAND_STAMPED
            else "paired with the references by log order (a bag without /tde/command_stamped)"
        )
        lines.append(f"{s['label']}: torque for {s['tau_paired']} of {s['samples_total']} samples, {how}")
        joints = sum(1 for k in s["metrics"] if k.startswith("tau_rms_"))
        if joints > 2:  # the table's columns show joints 1 and 2
            m = s["metrics"]
            lines.append(
                f"{s['label']}: {s['robot']}, every joint: tau rms "
                + "/".join(f"{m[f'tau_rms_{j}']:.2f}" for j in range(1, joints + 1))
                + " N m, chatter "
                + "/".join(f"{m[f'chattering_per_s_{j}']:.0f}" for j in range(1, joints + 1))
                + " N m/s"
            )
        if s.get("controller_counts"):
            shown = ", ".join(f"{k} {v}" for k, v in s["controller_counts"].items() if k in REPORTED_COUNTS)
            lines.append(f"{s['label']}: controller (its last report): {shown}")
    return "\n".join(lines)


def paper_comparison(scores):
    """afntsm's MAX and RMS as fractions of the other two laws', beside the paper's, when the bags
    are the three variants on one case the paper reports (1 or 2), on the paper's arm; None
    otherwise."""
    cases = {s["case"] for s in scores}
    if len(cases) != 1 or any(s.get("robot", "planar2") != "planar2" for s in scores):
        return None
    case = cases.pop()
    rows = paper_ratio_rows({s["variant"]: s["metrics"] for s in scores if s["variant"]}, case)
    if not rows or rows[0][3] is None:
        return None
    return {"case": case, "rows": {key: (rj, rt, *paper) for key, rj, rt, paper in rows}}


def report_scenario(scores) -> str:
    from tde_core.figures import scenario_text

    robots = sorted({s.get("robot", "planar2") for s in scores})
    arm = "" if robots == ["planar2"] else "robot " + ", ".join(robots)  # the paper's arm goes unnamed
    return scenario_text(
        (s["case"] for s in scores), (s["reading"] for s in scores), (_seed_text(s) for s in scores), arm
    )


def _seed_text(score):
    """The simulator's seed; None for a bag with no simulator; "not recorded" for a simulator
    that did not name its scenario."""
    if score["seed"] is not None or not score["simulator"]:
        return score["seed"]
    return "not recorded"


def public(score) -> dict:
    return {k: v for k, v in score.items() if not k.startswith("_")}


def write_report(scores, out_dir) -> dict:
    from tde_core.figures import write_figures

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    labels = {}
    for s in scores:  # unique labels for the figures
        label = s["label"]
        labels[label] = labels.get(label, 0) + 1
        if labels[label] > 1:
            s["label"] = f"{label}#{labels[label]}"
    runs = {s["label"]: dict(s["_run"].as_run(), variant=s["variant"]) for s in scores}
    metrics = {s["label"]: s["metrics"] for s in scores}
    paper = paper_comparison(scores)
    ratios = [(key, rj, rt, (pj, pt)) for key, (rj, rt, pj, pt) in paper["rows"].items()] if paper else []
    figures = write_figures(runs, metrics, str(out), report_scenario(scores), ratios)
    (out / "metrics.json").write_text(
        json.dumps({"runs": [public(s) for s in scores], "paper": paper, "units": UNITS}, indent=2)
    )

    def near(path):  # a path as seen from the report's folder, so that the folder can move
        return Path(os.path.relpath(Path(path).absolute(), out.absolute())).as_posix()

    md = [
        "# Tracking report",
        "",
        ", ".join(s["label"] for s in scores) + " | " + report_scenario(scores),
        "",
        "```",
        format_table(scores),
        "```",
        "",
    ]
    md += [
        f"- [`{near(s['bag'])}`]({near(s['bag'])}): {s['variant'] or 'unknown variant'}, case {s['case']}, "
        f"reading {s['reading']}, seed {_seed_text(s) or 'none (no simulator)'}, "
        f"x from `{s['x_source']}`, window {s['metrics']['window']} s ({s['window_note']})"
        + (" — **partial**" if s["partial"] else "")
        for s in scores
    ]
    md += [""] + [f"![{name}]({near(p)})" for name, p in figures.items()]
    animated = write_animation(scores, out)
    if animated:
        figures["animation"] = str(out / "animation.gif")
        md += ["", f"![the arm over the scoring window, {animated}](animation.gif)"]
    (out / "report.md").write_text("\n".join(md) + "\n")
    return figures


REPORT_ANIMATION_S = 5.0  # the report's GIF plays the scoring window in at most this long


def write_animation(scores, out: Path) -> str | None:
    """`out`/animation.gif: the arm, the desired path and the trail of one run over its scoring
    window (tde_analysis.animate) in at most REPORT_ANIMATION_S, of afntsm's run when the report
    holds one, else of the first; its label, or None when that bag has no joint states."""
    from .animate import animate, arm_kinematics, plant_length_scale
    from .bag_run import load_run

    s = next((s for s in scores if s["variant"] == "afntsm"), scores[0]) if scores else None
    if s is None:
        return None
    try:
        run = s["_run"] if s["_run"].theta is not None else load_run(s["bag"])  # scored without the joints
        kin, scale = arm_kinematics(s["bag"]), plant_length_scale(s["bag"])
    except ValueError:  # a bag the scoring read but whose joints or arm cannot be (the table stands)
        return None
    if run.theta is None:  # a bag without /joint_states
        return None
    window = s["metrics"]["window"]
    speed = max(1.0, (window[1] - window[0]) / REPORT_ANIMATION_S)
    animate(run, kin, out / "animation.gif", window, title=s["label"], length_scale=scale, speed=speed)
    return s["label"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tde-score", description=__doc__.split("\n\n")[0])
    ap.add_argument("bags", nargs="+", metavar="BAG")
    ap.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"))
    ap.add_argument("--threshold", type=float, default=1e-3, help="convergence threshold [m] (default 1e-3)")
    ap.add_argument(
        "--hold",
        type=float,
        default=DEFAULT_HOLD_S,
        metavar="S",
        help=f"converged: below the threshold to the end, for at least S seconds (default {DEFAULT_HOLD_S:g})",
    )
    ap.add_argument(
        "--max-age",
        type=float,
        default=DEFAULT_MAX_AGE_S,
        metavar="S",
        help=f"join a reference to the latest pose stamped at most S seconds before it (default {DEFAULT_MAX_AGE_S})",
    )
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--report", metavar="DIR")
    args = ap.parse_args(argv)
    if not 0 <= args.hold < float("inf"):
        ap.error(f"--hold is a duration in seconds, 0 or more; got {args.hold}")
    progress = ProgressLine("scoring")
    scores = []
    for i, path in enumerate(args.bags, 1):
        try:
            scores.append(
                score_bag(
                    path,
                    args.window,
                    args.threshold,
                    switching=bool(args.report),
                    max_age_s=args.max_age,
                    hold_s=args.hold,
                )
            )
        except ValueError as exc:
            print(f"tde-score: {exc}", file=sys.stderr)
            return 2
        progress.update(i / len(args.bags), f"{i}/{len(args.bags)} {os.path.basename(os.path.normpath(path))}")
    progress.close()
    if args.report:
        write_report(scores, args.report)
    print(format_table(scores))
    if args.json:
        Path(args.json).write_text(json.dumps([public(s) for s in scores], indent=2))
    if args.report:
        print(f"report: {Path(args.report).absolute() / 'report.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""tde-replay: republish a bag on ROS at its recorded timing (the stand-in for
`ros2 bag play`, which this machine lacks), or feed its measurements to
another controller variant in-process (--counterfactual).

Republishing sends the recorded CDR bytes untouched, in log-time order, with
the gaps between log times divided by --rate.

Counterfactual: the recorded /joint_states (+ /ee_pose) go through
tde_core's law for VARIANT, step by step, as the controller node would have
received them (tau(t-L) from the recorded effort, as the node's default), and
the computed commands are compared with the recorded ones. For bags from a
real arm, where the loop cannot be re-run.
"""

from __future__ import annotations

import argparse
import bisect
import json
import math
import sys
import time

import numpy as np

from tde_msgs_bridge import contract as c
from tde_msgs_bridge.ros_env import apply_ros_defaults

from .bag import open_bag
from .bag_run import command_stamped_row, json_docs, sent_torques, torque_of_reference


def republish(
    path,
    rate: float = 1.0,
    topics=None,
    wait_subscribers: int = 0,
    wait_timeout: float = 30.0,
    with_commands: bool = False,
) -> dict:
    """Publish the bag's messages on ROS; returns {topic: count published}. Without `topics`, all
    but the torque commands, unless `with_commands`: an arm driver listening would execute them,
    open loop (a topic asked for by name is published)."""
    if not rate > 0:
        raise ValueError(f"--rate must be > 0, got {rate}")
    if topics is None and not with_commands:

        def topics(available):  # open_bag takes the bag's topics to a selection
            return set(available) - {c.COMMANDS}

    contents = open_bag(path, topics, raw=True)
    if topics and not callable(topics):
        missing = [t for t in topics if t not in contents.raw]
        if missing:
            raise ValueError(f"{path}: no topic(s) {missing} in the bag; it has {sorted(contents.raw)}")
    stream = sorted(
        ((t_ns, topic, data) for topic, entries in contents.raw.items() for t_ns, data in entries), key=lambda e: e[0]
    )
    apply_ros_defaults()
    import rclpy

    from tde_msgs_bridge.node_runner import init_ros, make_executor, shutdown

    stop = init_ros()
    node = rclpy.create_node("replay")
    pubs = {}
    for topic in contents.raw:
        qos = c.status_qos() if topic in c.LATCHED_TOPICS else c.lossless_qos()
        # a contract topic goes out relative (the replay's namespace, --ros-args -r __ns:=...); others as recorded
        name = c.node_topic(topic) if topic in c.TOPIC_TYPES else topic
        pubs[topic] = node.create_publisher(c.msg_class(contents.types[topic]), name, qos)
    executor = make_executor(node)
    deadline = time.monotonic() + wait_timeout
    while wait_subscribers and not stop and time.monotonic() < deadline:
        if all(p.get_subscription_count() >= wait_subscribers for p in pubs.values()):
            break
        executor.spin_once(timeout_sec=0.05)
    time.sleep(0.5 if wait_subscribers else 0.0)
    counts = {t: 0 for t in pubs}
    t0_bag, t0_wall = (stream[0][0] if stream else 0), time.monotonic()
    for t_ns, topic, data in stream:
        if stop:
            break
        delay = t0_wall + (t_ns - t0_bag) / 1e9 / rate - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        pubs[topic].publish(data)  # rclpy publishes serialized bytes as they are
        counts[topic] += 1
    shutdown(executor, node, ack_timeout_s=30.0)  # every reliable reader has all of it
    return counts


def counterfactual(path, variant: str, params: dict) -> dict:
    """Commands VARIANT would have sent on the recorded measurements, against the recorded ones.

    The recorded states, each with its pose as the live controller paired them (by stamp), and only
    those it answered when the bag says so (/tde/command_stamped), go through what the controller
    node runs: inputs.InputPairing (checks, pairing by the recorded `sync`) and
    tde_core.controller.TDEController (time base, restarts, torque source, effort limit), with the
    recorded settings and gains (of the recorded variant), then `params` over them. A rejected input
    is answered with the safe command, as the node does; the node's watchdog, which runs on the
    wall clock, is not replayed."""
    from tde_core.controller import SAFETY_DEFAULTS, START_DEFAULTS, TDEController
    from tde_core.laws import default_params
    from tde_core.laws.factory import PLANAR_ONLY, REDUNDANT_DEFAULTS
    from tde_core.plausibility import PLAUSIBILITY_DEFAULTS
    from tde_core.references import reference_of
    from tde_core.scenarios import make_scenario
    from tde_core.validation import require_choice
    from tde_description import DESCRIPTIONS
    from tde_msgs_bridge.inputs import SYNCS, InputPairing

    msgs = open_bag(path).messages
    if not msgs.get(c.JOINT_STATES):
        raise ValueError(f"{path}: bag has no {c.JOINT_STATES}")
    config = json_docs([(t, m.data) for t, m in msgs.get(c.CONTROLLER_CONFIG, [])])
    recorded = config[-1] if config else {}
    # The recorded gains when replaying the recorded variant, then the given overrides.
    params = {**(recorded.get("params") or {}), **params} if variant == recorded.get("variant") else dict(params)
    robot = params.pop("robot", recorded.get("robot", "planar2"))
    try:
        description = DESCRIPTIONS[robot]
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    arm = robot != "planar2"
    setting = {
        k: params.pop(k, recorded.get(k, default))
        for k, default in (
            ("case", "nominal"),
            ("reading", "plant"),
            ("cumulative", False),
            ("joints", c.JOINT_NAMES),
            ("sync", "exact"),
            ("pose_max_age_s", 0.1),
            ("reference", "circle"),
            ("trajectory_centre", (1.0, 1.0)),
            ("trajectory_radius", 0.6),
            ("trajectory_omega", math.pi / 5.0),
        )
    }
    # older bags recorded none of these: the controller's defaults when they were made
    policy = {
        k: params.pop(k, recorded.get(k, default))
        for k, default in (
            ("effort_limit", (500.0, 500.0)),
            ("trajectory_time", "stamp"),
            ("tde_torque_source", "measured"),
            ("on_bad_input", "hold"),
            *SAFETY_DEFAULTS.items(),
            *START_DEFAULTS.items(),
            # pose_accel_max came with the margin's growth: before, the margin was fixed
            *{**PLAUSIBILITY_DEFAULTS, "pose_accel_max": 0.0}.items(),
        )
    }
    gains = set(default_params(variant))
    if arm:  # the gains of validate_params on an n-joint arm: no 2-link estimate, a redundant arm's own
        gains = (gains - PLANAR_ONLY) | (
            set(REDUNDANT_DEFAULTS) | {"home"} if variant != "joint_ntsm" and description.n > description.m else set()
        )
    unknown = sorted(set(params) - gains)
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {unknown} for {variant} on {robot}; valid: its gains "
            f"{sorted(gains)} and the settings {sorted({**setting, **policy, 'robot': robot})}"
        )
    setting["joints"] = c.validate_joints(setting["joints"], description.n)
    require_choice("sync", setting["sync"], SYNCS)
    same_time = policy["trajectory_time"] == recorded.get("trajectory_time")
    try:  # every recorded value is checked where it is used; a value of the wrong kind is said so
        if arm:  # the arm's estimate, as the node builds it (tde_core.arms.ArmEstimate)
            from tde_core.arms import ArmEstimate, arm_scenario

            estimate = ArmEstimate(robot, arm_scenario(robot, str(setting["case"])))
            trajectory, lengths = None, None
            params = estimate.law_params(variant, params)
        else:
            estimate = None
            trajectory = reference_of(
                setting["reference"],
                setting["trajectory_centre"],
                setting["trajectory_radius"],
                setting["trajectory_omega"],
            )
            lengths = make_scenario(
                str(setting["case"]), setting["reading"], cumulative=setting["cumulative"]
            ).estimated_lengths()
        core = TDEController(
            variant,
            params,
            trajectory=trajectory,
            hold_at_start=setting["reference"] in ("hold", "topic"),
            estimated_lengths=lengths,
            time_origin=recorded.get("time_origin_ns") if same_time else None,
            arm=estimate,
            **policy,
        )
    except TypeError as exc:
        raise ValueError(f"{path}: the recorded /tde/controller_config cannot be used ({exc})") from None
    ours, stamps = [], []  # every command the node would have sent, and the stamp it answers

    def compute(stamp, theta, dtheta, effort, xy, pose_ns):
        ns = c.stamp_to_ns(stamp)
        step = core.update(ns, theta, dtheta, effort, xy, pose_ns)
        if step.went_back:
            inputs.forget_unmatched(ns)
        if step.rejected:
            reject(step.rejected)
            return
        ours.append(step.tau)
        stamps.append(ns)

    def reject(exc):
        if core.fault is None and core.reject(str(exc)) is None:
            ours.append(core.safe_command())
            stamps.append(None)  # a safe command answers no state
        # during a protective stop the node answers no state (its ramp runs on the wall clock)

    runs = []

    def on_status(m):
        """The simulator's run ids, as the node hears them: a new one announces a new run."""
        try:
            run_id = c.json_doc(m.data).get("run_id")
        except ValueError:
            return
        if isinstance(run_id, str) and (not runs or runs[-1] != run_id):
            if runs:
                core.announce_new_run()
            runs.append(run_id)

    inputs = InputPairing(
        setting["joints"],
        variant != "joint_ntsm",
        setting["sync"],
        compute,
        reject,
        setting["pose_max_age_s"],
        task_axes=description.task_axes,
    )
    # The states as the live controller saw them: each with its pose (sync exact: the pose of its
    # stamp; latest: the newest pose stamped at or before it), not in the recorder's log order, in
    # which a pose was up to 216 ms late; and, where the bag says which (/tde/command_stamped),
    # only the states the live controller answered (in real time it skips states it was too late
    # for). The statuses go in log order among the states (a new run's id).
    sent_rows = [(t, command_stamped_row(m)) for t, m in msgs.get(c.COMMAND_STAMPED, [])]
    answered = {row[0] for _, row in sent_rows} if sent_rows else None
    poses = {c.stamp_to_ns(m.header.stamp): m for _, m in msgs.get(c.EE_POSE, [])}
    pose_stamps = sorted(poses)

    def pose_for(ns):
        if setting["sync"] == "exact":
            return poses.get(ns)
        i = bisect.bisect_right(pose_stamps, ns) - 1
        return poses[pose_stamps[i]] if i >= 0 else None

    skipped = 0
    stream = sorted(
        [(t, 1, m) for t, m in msgs[c.JOINT_STATES]] + [(t, 0, m) for t, m in msgs.get(c.SIM_STATUS, [])],
        key=lambda e: e[:2],
    )  # log order; a status logged with a state first
    for _, kind, m in stream:
        if kind == 0:
            on_status(m)
            continue
        ns = c.stamp_to_ns(m.header.stamp)
        if answered is not None and ns not in answered:
            skipped += 1
            continue
        pose = pose_for(ns) if variant != "joint_ntsm" else None
        if pose is not None:
            inputs.on_pose(pose)
        inputs.on_joint_state(m)
    # Compared state by state: the torque the live controller sent for a stamp (/tde/command_stamped;
    # in older bags the recorded command answering the reference of that stamp, paired by log time as
    # scoring pairs them, bag_run.torque_of_reference), against ours for that stamp.
    if answered is not None:
        recorded_of = {s: np.array(tau) for s, tau in sent_torques(sent_rows, setting["joints"]).items()}
    else:
        refs = msgs.get(c.REFERENCE, [])
        recorded_tau = torque_of_reference(
            refs,
            [(t, tuple(np.asarray(m.data, float).tolist())) for t, m in msgs.get(c.COMMANDS, [])],
            description.n,
        )
        recorded_of = {c.stamp_to_ns(m.header.stamp): tau for (_, m), tau in zip(refs, recorded_tau)}
    pairs = [
        (tau, recorded_of[ns])
        for tau, ns in zip(ours, stamps)
        if ns is not None and ns in recorded_of and np.all(np.isfinite(recorded_of[ns]))
    ]
    n = len(pairs)
    mine, theirs = (np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])) if n else (None, None)
    diff = mine - theirs if n else None
    return {
        "bag": str(path),
        "variant": variant,
        "recorded_variant": recorded.get("variant"),
        "steps": len(ours),
        "compared": n,
        "skipped": skipped,
        "paired_by": c.COMMAND_STAMPED if answered is not None else "log order",
        "max_abs_diff": np.abs(diff).max(axis=0).tolist() if n else None,
        "rms_diff": np.sqrt(np.mean(diff**2, axis=0)).tolist() if n else None,
        "max_rel_diff": float(np.max(np.abs(diff) / np.maximum(np.abs(theirs), 1e-12))) if n else None,
        "commands": np.array(ours),
        "stamps_ns": np.array(stamps, dtype=object),  # None: a safe command
        "recorded_commands": np.array([np.asarray(m.data, float) for _, m in msgs.get(c.COMMANDS, [])]),
    }


def _params(items):
    out = {}
    for item in items or []:
        name, sep, value = item.partition(":=")
        if not sep:
            raise ValueError(f"--param takes name:=value, got {item!r}")
        try:
            val = json.loads(value)
        except ValueError:
            val = value
        out[name] = val
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tde-replay", description=__doc__.split("\n\n")[0])
    ap.add_argument("bag")
    ap.add_argument("--rate", type=float, default=1.0, help="playback speed factor (default 1)")
    ap.add_argument("--topics", nargs="+", help="only these topics")
    ap.add_argument(
        "--with-commands",
        action="store_true",
        help=f"also publish {c.COMMANDS} (left out by default: an arm driver would execute them)",
    )
    ap.add_argument(
        "--wait-subscribers",
        type=int,
        default=0,
        metavar="N",
        help="wait until every topic has N subscribers before playing",
    )
    ap.add_argument("--counterfactual", metavar="VARIANT")
    ap.add_argument("--param", action="append", metavar="NAME:=VALUE")
    args = ap.parse_args(argv)
    try:
        if args.counterfactual:
            res = counterfactual(args.bag, args.counterfactual, _params(args.param))
            print(
                f"{res['variant']} on {res['bag']} (recorded: {res['recorded_variant']}): {res['steps']} steps, "
                f"{res['compared']} compared; {res['skipped']} states the live controller did not answer "
                f"left out (recorded torques paired by {res['paired_by']})"
            )
            if res["compared"]:
                print(
                    f"  |command - recorded| max {np.round(res['max_abs_diff'], 6).tolist()} N m, "
                    f"RMS {np.round(res['rms_diff'], 6).tolist()} N m, max relative {res['max_rel_diff']:.3g}"
                )
            return 0
        counts = republish(args.bag, args.rate, args.topics, args.wait_subscribers, with_commands=args.with_commands)
    except ValueError as exc:
        print(f"tde-replay: {exc}", file=sys.stderr)
        return 2
    print("published " + ", ".join(f"{t}={n}" for t, n in counts.items()))
    from tde_msgs_bridge.node_runner import end_process

    end_process(0)  # rclpy has run: as a node's process ends (no finalization of its objects)


if __name__ == "__main__":
    raise SystemExit(main())

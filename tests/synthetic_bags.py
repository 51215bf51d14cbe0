"""Bags with known content, written with rosbags (no ROS processes)."""

import json

import numpy as np
from rosbags.typesys import Stores, get_typestore

from tde_analysis.bag import write_bag
from tde_msgs_bridge import contract as c

STORE = get_typestore(Stores.ROS2_JAZZY)
T = STORE.types
PERIOD_NS = 1_000_000


def _header(stamp_ns):
    sec, ns = divmod(stamp_ns, 1_000_000_000)
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=ns), frame_id="base_link")


def _pose(stamp_ns, xy):
    P = T["geometry_msgs/msg/Pose"]
    return T["geometry_msgs/msg/PoseStamped"](
        header=_header(stamp_ns),
        pose=P(
            position=T["geometry_msgs/msg/Point"](x=float(xy[0]), y=float(xy[1]), z=0.0),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        ),
    )


def _string(doc):
    return T["std_msgs/msg/String"](data=json.dumps(doc))


def known_error_records(
    duration=20.0,
    with_true=True,
    variant="task_ntsm",
    with_switching=False,
    joint_names=c.JOINT_NAMES,
    config_joints=None,
    stamp_base_ns=0,
    pose_lag_ns=0,
    joint_lag_ns=0,
    safe_command_steps=(),
    lost_command_steps=(),
    sim_status="finished",
    config_extra=None,
    stamped_commands=False,
    command_log_lag_ns=0,
    seed=None,
):
    """x_d on the circle, x = x_d - e(t) with e known; torque tau_k = (sin k, cos k); with_switching:
    /tde/diagnostics with the switching term u_sw = (k, -k) / 1000 among other fields.
    /joint_states carries `joint_names` in that order; the controller's joints (`config_joints`,
    recorded in its config when given, else joint1, joint2) are at 0.1 and 0.2 rad, any other
    joint at -5 rad.

    As a real arm's bag: step k is stamped stamp_base_ns + k ms (a driver's wall clock: ~1.7e9 s);
    the poses (/ee_pose, /sim/ee_pose_true) pose_lag_ns and /joint_states joint_lag_ns before it
    (a tracker or driver on its own clock); after the command of each of `safe_command_steps` the
    controller sends two safe commands (99, -99) without a reference (watchdog, rejected input);
    the command of each of `lost_command_steps` is missing. `sim_status`: the final /sim/status
    state, "running" for none final, None for no /sim/status topic (no simulator).
    `stamped_commands`: /tde/command_stamped with each torque (the controller's joints, reversed in
    the message: paired by name); `command_log_lag_ns`: the recorder logs every command that much
    late (as a loaded recorder did, by up to 0.28 s). `seed`: a first "running" /sim/status names the
    scenario with it (case 1, reading plant)."""
    n = int(round(duration * 1000)) + 1
    t = np.arange(n) / 1000.0
    e = np.stack([0.002 * np.sin(2 * np.pi * 0.3 * t) + 0.001, -0.003 * np.cos(2 * np.pi * 0.7 * t)], axis=1)
    x_d = np.stack([1 + 0.6 * np.cos(np.pi * t / 5), 1 + 0.6 * np.sin(np.pi * t / 5)], axis=1)
    x = x_d - e
    tau = np.stack([np.sin(np.arange(n) * 0.01), np.cos(np.arange(n) * 0.01)], axis=1)
    config = {"variant": variant, "params": {}, "case": "1", "reading": "plant"}
    if config_joints is not None:
        config["joints"] = list(config_joints)
    config.update(config_extra or {})
    recs = [(c.CONTROLLER_CONFIG, "std_msgs/msg/String", 1, _string(config))]
    if seed is not None and sim_status is not None:
        recs.append(
            (
                c.SIM_STATUS,
                "std_msgs/msg/String",
                2,
                _string(
                    {
                        "state": "running",
                        "steps": n,
                        "scenario": {"case": "1", "reading": "plant", "cumulative": False, "seed": seed},
                    }
                ),
            )
        )
    angle = dict(zip(config_joints or c.JOINT_NAMES, (0.1, 0.2)))
    js_position = np.array([angle.get(name, -5.0) for name in joint_names])
    JS = T["sensor_msgs/msg/JointState"]
    MA = T["std_msgs/msg/Float64MultiArray"]
    layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
    safe_steps, lost_steps, commands = set(safe_command_steps), set(lost_command_steps), 0
    for k in range(n):
        log, stamp = 10_000 + k * PERIOD_NS, stamp_base_ns + k * PERIOD_NS
        recs.append(
            (
                c.JOINT_STATES,
                "sensor_msgs/msg/JointState",
                log,
                JS(
                    header=_header(stamp - joint_lag_ns),
                    name=list(joint_names),
                    position=js_position,
                    velocity=np.zeros(len(joint_names)),
                    effort=np.zeros(len(joint_names)),
                ),
            )
        )
        recs.append((c.EE_POSE, "geometry_msgs/msg/PoseStamped", log + 1, _pose(stamp - pose_lag_ns, x[k] + 0.01)))
        if with_true:
            recs.append((c.EE_POSE_TRUE, "geometry_msgs/msg/PoseStamped", log + 2, _pose(stamp - pose_lag_ns, x[k])))
        recs.append((c.REFERENCE, "geometry_msgs/msg/PoseStamped", log + 3, _pose(stamp, x_d[k])))
        if k not in lost_steps:
            recs.append(
                (
                    c.COMMANDS,
                    "std_msgs/msg/Float64MultiArray",
                    log + 4 + command_log_lag_ns,
                    MA(layout=layout, data=tau[k]),
                )
            )
            commands += 1
            if stamped_commands:
                names = list(config_joints or c.JOINT_NAMES)[::-1]
                recs.append(
                    (
                        c.COMMAND_STAMPED,
                        "sensor_msgs/msg/JointState",
                        log + 4 + command_log_lag_ns,
                        JS(
                            header=_header(stamp),
                            name=names,
                            position=np.zeros(0),
                            velocity=np.zeros(0),
                            effort=tau[k][::-1].copy(),
                        ),
                    )
                )
        if with_switching:
            recs.append(
                (
                    c.DIAGNOSTICS,
                    "sensor_msgs/msg/JointState",
                    log + 5,
                    JS(
                        header=_header(stamp),
                        name=["s_0", "u_sw_0", "u_sw_1"],
                        position=np.array([0.5, k / 1000.0, -k / 1000.0]),
                        velocity=np.zeros(0),
                        effort=np.zeros(0),
                    ),
                )
            )
        if k in safe_steps:
            for extra in (6, 7):
                recs.append(
                    (
                        c.COMMANDS,
                        "std_msgs/msg/Float64MultiArray",
                        log + extra,
                        MA(layout=layout, data=np.array([99.0, -99.0])),
                    )
                )
                commands += 1
    published = {c.JOINT_STATES: n, c.EE_POSE: n, c.COMMANDS: commands, c.REFERENCE: n}
    if with_true:
        published[c.EE_POSE_TRUE] = n
    if sim_status is not None:
        recs.append(
            (
                c.SIM_STATUS,
                "std_msgs/msg/String",
                10_000 + n * PERIOD_NS,
                _string({"state": sim_status, "published": published, "steps": n}),
            )
        )
    truth = {"t": t, "e": e, "x": x, "x_d": x_d, "tau": tau}
    if with_switching:
        truth["switching"] = np.stack([np.arange(n) / 1000.0, -np.arange(n) / 1000.0], axis=1)
    return recs, truth


def write_known_bag(path, registered=(), **kw):
    recs, truth = known_error_records(**kw)
    write_bag(path, recs, registered)
    return truth

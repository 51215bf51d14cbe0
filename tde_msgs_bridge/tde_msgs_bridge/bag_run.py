"""A recorded run as numpy arrays (the same shape of data as tde_core's
in-process log), ready for tde_core.metrics and tde_core.figures.

Samples are joined on the header stamp of step k: x_d from /tde/reference,
x from /sim/ee_pose_true when the bag has it (a simulated run), else from
/ee_pose (a real arm), theta from /joint_states (when read), torques from the
commands, in the order of the references they answer.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import contract as c
from .bag import BagContents, open_bag


@dataclasses.dataclass
class BagRun:
    path: str
    t: np.ndarray
    x_d: np.ndarray
    x: np.ndarray
    x_source: str
    theta: np.ndarray | None  # None when /joint_states was not read
    tau: np.ndarray          # commands in arrival order, aligned to the states they answer
    switching: np.ndarray | None
    counts: dict

    def as_run(self) -> dict:
        return {"t": self.t, "x_d": self.x_d, "x": self.x, "tau": self.tau, "switching": self.switching}

    @property
    def error_norm(self) -> np.ndarray:
        return np.linalg.norm(self.x_d - self.x, axis=1)


def _by_stamp(entries):
    return {c.stamp_to_ns(m.header.stamp): m for _, m in entries}


def run_topics(available, switching: bool = True, joints: bool = True) -> set:
    """The topics `load_run` needs from a bag with `available` topics: /sim/ee_pose_true if there,
    else /ee_pose; /joint_states only for the joint angles, /tde/diagnostics only for the
    switching term (scoring needs neither)."""
    wanted = {c.REFERENCE, c.COMMANDS, c.SIM_STATUS, c.CONTROLLER_CONFIG}
    wanted.add(c.EE_POSE_TRUE if c.EE_POSE_TRUE in available else c.EE_POSE)
    if joints:
        wanted.add(c.JOINT_STATES)
    if switching:
        wanted.add(c.DIAGNOSTICS)
    return wanted


def _xy(entries, stamps):
    """(len(stamps), 2) positions of the pose messages with those stamps."""
    points = {s: (m.pose.position.x, m.pose.position.y) for s, m in entries.items()}
    return np.array([points[s] for s in stamps], float).reshape(-1, 2)


def load_run(path, contents: BagContents | None = None) -> BagRun:
    contents = contents or open_bag(path, run_topics)
    msgs, counts = contents.messages, contents.counts
    missing = [t for t in (c.REFERENCE,) if not msgs.get(t)]
    x_topic = c.EE_POSE_TRUE if msgs.get(c.EE_POSE_TRUE) else c.EE_POSE
    if not msgs.get(x_topic):
        missing.append(f"{c.EE_POSE_TRUE} or {c.EE_POSE}")
    if missing:
        raise ValueError(f"{path}: bag lacks the topic(s) needed for scoring: {', '.join(missing)}; "
                         f"it has {', '.join(sorted(t for t in msgs if msgs[t])) or 'no messages'}")
    ref, pose = _by_stamp(msgs[c.REFERENCE]), _by_stamp(msgs[x_topic])
    stamps = set(ref) & set(pose)
    js = _by_stamp(msgs[c.JOINT_STATES]) if c.JOINT_STATES in msgs else None
    if js is not None:
        stamps &= set(js)
    stamps = sorted(stamps)
    t = np.array(stamps, float) / 1e9
    x_d, x = _xy(ref, stamps), _xy(pose, stamps)
    theta = None if js is None else np.array([js[s].position[:2] for s in stamps], float).reshape(-1, 2)
    # The controller publishes one command per reference, in the same order.
    ref_order = [c.stamp_to_ns(m.header.stamp) for _, m in msgs[c.REFERENCE]]
    nan = (np.nan, np.nan)
    cmd_of = {s: (m.data if len(m.data) == 2 else nan) for s, (_, m) in zip(ref_order, msgs.get(c.COMMANDS, []))}
    tau = np.array([cmd_of.get(s, nan) for s in stamps], float).reshape(-1, 2)
    diag = _by_stamp(msgs.get(c.DIAGNOSTICS, []))
    switching = None
    if diag and all(s in diag for s in stamps):
        names = list(diag[stamps[0]].name)
        if "u_sw_0" in names:
            i0, i1 = names.index("u_sw_0"), names.index("u_sw_1")
            switching = np.array([[diag[s].position[i0], diag[s].position[i1]] for s in stamps])
    return BagRun(str(path), t, x_d, x, x_topic, theta, tau, switching, counts)

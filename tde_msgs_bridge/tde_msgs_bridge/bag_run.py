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


def _stamps(entries) -> np.ndarray:
    return np.fromiter((c.stamp_to_ns(m.header.stamp) for _, m in entries), np.int64, len(entries))


def _positions(entries) -> np.ndarray:
    """(n, 2) x, y of pose messages, in message order."""
    points = [m.pose.position for _, m in entries]
    return np.fromiter((v for p in points for v in (p.x, p.y)), float, 2 * len(points)).reshape(-1, 2)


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
    # Join on the stamp (each stamp once: the intersection is sorted and unique).
    ref_stamps, pose_stamps = _stamps(msgs[c.REFERENCE]), _stamps(msgs[x_topic])
    stamps, i_ref, i_pose = np.intersect1d(ref_stamps, pose_stamps, assume_unique=False, return_indices=True)
    js = None
    if c.JOINT_STATES in msgs:
        js_stamps = _stamps(msgs[c.JOINT_STATES])
        stamps, keep, i_js = np.intersect1d(stamps, js_stamps, return_indices=True)
        i_ref, i_pose = i_ref[keep], i_pose[keep]
        js = [msgs[c.JOINT_STATES][i][1] for i in i_js]
    t = stamps.astype(float) / 1e9
    x_d, x = _positions(msgs[c.REFERENCE])[i_ref], _positions(msgs[x_topic])[i_pose]
    theta = None if js is None else np.array([m.position[:2] for m in js], float).reshape(-1, 2)
    # The controller publishes one command per reference, in the same order: command i answers
    # reference i.
    tau_of_ref = np.full((len(ref_stamps), 2), np.nan)
    for i, (_, m) in enumerate(msgs.get(c.COMMANDS, [])[:len(ref_stamps)]):
        if len(m.data) == 2:
            tau_of_ref[i] = m.data
    tau = tau_of_ref[i_ref]
    stamps = stamps.tolist()
    diag = _by_stamp(msgs.get(c.DIAGNOSTICS, []))
    switching = None
    if diag and stamps and all(s in diag for s in stamps):
        names = list(diag[stamps[0]].name)
        if "u_sw_0" in names:
            i0, i1 = names.index("u_sw_0"), names.index("u_sw_1")
            switching = np.array([[diag[s].position[i0], diag[s].position[i1]] for s in stamps])
    return BagRun(str(path), t, x_d, x, x_topic, theta, tau, switching, counts)

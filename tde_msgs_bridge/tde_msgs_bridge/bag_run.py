"""A recorded run as numpy arrays (the same shape of data as tde_core's
in-process log), ready for tde_core.metrics and tde_core.figures.

Samples are joined on the header stamp of step k: x_d from /tde/reference,
x from /sim/ee_pose_true when the bag has it (a simulated run), else from
/ee_pose (a real arm), torques from the /joint_states effort of the next
step (the torque applied over [t_k, t_k+1]) or, if missing, the commands.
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
    theta: np.ndarray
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


def load_run(path, contents: BagContents | None = None) -> BagRun:
    msgs = (contents or open_bag(path)).messages
    counts = {t: len(v) for t, v in msgs.items()}
    missing = [t for t in (c.JOINT_STATES, c.REFERENCE) if not msgs.get(t)]
    x_topic = c.EE_POSE_TRUE if msgs.get(c.EE_POSE_TRUE) else c.EE_POSE
    if not msgs.get(x_topic):
        missing.append(f"{c.EE_POSE_TRUE} or {c.EE_POSE}")
    if missing:
        raise ValueError(f"{path}: bag lacks the topic(s) needed for scoring: {', '.join(missing)}; "
                         f"it has {', '.join(sorted(t for t in msgs if msgs[t])) or 'no messages'}")
    ref, pose, js = _by_stamp(msgs[c.REFERENCE]), _by_stamp(msgs[x_topic]), _by_stamp(msgs[c.JOINT_STATES])
    stamps = sorted(set(ref) & set(pose) & set(js))
    t = np.array(stamps, float) / 1e9
    x_d = np.array([[ref[s].pose.position.x, ref[s].pose.position.y] for s in stamps])
    x = np.array([[pose[s].pose.position.x, pose[s].pose.position.y] for s in stamps])
    theta = np.array([np.asarray(js[s].position, float)[:2] for s in stamps])
    # The controller publishes one command per reference, in the same order.
    cmds = [np.asarray(m.data, float) for _, m in msgs.get(c.COMMANDS, [])]
    ref_order = [c.stamp_to_ns(m.header.stamp) for _, m in msgs[c.REFERENCE]]
    cmd_of = {s: cmds[i] for i, s in enumerate(ref_order) if i < len(cmds) and cmds[i].shape == (2,)}
    tau = np.array([cmd_of.get(s, [np.nan, np.nan]) for s in stamps])
    diag = _by_stamp(msgs.get(c.DIAGNOSTICS, []))
    switching = None
    if diag and all(s in diag for s in stamps):
        names = list(diag[stamps[0]].name)
        if "u_sw_0" in names:
            i0, i1 = names.index("u_sw_0"), names.index("u_sw_1")
            switching = np.array([[diag[s].position[i0], diag[s].position[i1]] for s in stamps])
    return BagRun(str(path), t, x_d, x, x_topic, theta, tau, switching, counts)

"""A recorded run as numpy arrays (the same shape of data as tde_core's
in-process log), ready for tde_core.metrics and tde_core.figures.

Samples are joined on the header stamp of each reference (x_d, /tde/reference,
stamped by the controller with the stamp of the joint state it answered): x
from /sim/ee_pose_true when the bag has it (a simulated run), else from
/ee_pose (a real arm), theta from /joint_states (when read; the joints are
matched by name, those of the controller's `joints` parameter as its
/tde/controller_config records them, else joint1, joint2), each the latest
message stamped at or before the reference and at most `max_age_s` older (our
simulator stamps them all alike, a real arm's tracker on its own clock);
torques from the command the recorder logged after the reference and before
the next one.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from tde_core.timebase import is_wall_clock_stamp
from tde_description import DESCRIPTIONS
from tde_msgs_bridge import contract as c

from .bag import BagContents, open_bag


@dataclasses.dataclass
class BagRun:
    path: str
    t: np.ndarray
    x_d: np.ndarray
    x: np.ndarray
    x_source: str
    theta: np.ndarray | None  # None when /joint_states was not read
    tau: np.ndarray  # the torque sent for each sample's state (NaN: none was recorded)
    switching: np.ndarray | None
    counts: dict
    t0_ns: int = 0  # the stamp t is measured from (run_time_origin_ns)
    # where tau comes from: /tde/command_stamped (paired by stamp), or for older bags the commands
    # paired with the references by log order (torque_of_reference)
    tau_source: str = c.COMMAND_STAMPED

    @property
    def tau_paired(self) -> int:
        """Samples with a torque."""
        return int(np.count_nonzero(np.all(np.isfinite(self.tau), axis=1)))

    def as_run(self) -> dict:
        return {"t": self.t, "x_d": self.x_d, "x": self.x, "tau": self.tau, "switching": self.switching}

    @property
    def error_norm(self) -> np.ndarray:
        return np.linalg.norm(self.x_d - self.x, axis=1)


def run_topics(available, switching: bool = True, joints: bool = True) -> set:
    """The topics `load_run` needs from a bag whose topics with messages are `available`:
    /sim/ee_pose_true if it holds any (a simulator's; our recorder registers it for a real arm
    too, with no message), else /ee_pose; /joint_states only for the joint angles, /tde/diagnostics only for the
    switching term (scoring needs neither)."""
    wanted = {c.REFERENCE, c.COMMANDS, c.COMMAND_STAMPED, c.SIM_STATUS, c.CONTROLLER_CONFIG, c.HEALTH}
    wanted.add(c.EE_POSE_TRUE if c.EE_POSE_TRUE in available else c.EE_POSE)
    if joints:
        wanted.add(c.JOINT_STATES)
    if switching:
        wanted.add(c.DIAGNOSTICS)
    return wanted


def _pose_row(m) -> tuple:
    p = m.pose.position
    return c.stamp_to_ns(m.header.stamp), p.x, p.y, p.z


# Rows hold Python numbers, not numpy scalars: a worker of open_bag pickles them ~5x faster.
def _joint_row(m) -> tuple:
    """(stamp, names, positions): a real arm's driver may order or add joints as it likes, so the
    joints are picked by name once the controller's `joints` are known (load_run)."""
    return c.stamp_to_ns(m.header.stamp), tuple(m.name), tuple(np.asarray(m.position, float).tolist())


def _switching_row(m) -> tuple:
    """(stamp, u_sw_0, u_sw_1, ...) of a diagnostics message (one per error axis), or (stamp,)
    when it has no switching term."""
    names = list(m.name)
    axes = [names.index(f"u_sw_{i}") for i in range(len(names)) if f"u_sw_{i}" in names]
    if len(axes) < 2:
        return (c.stamp_to_ns(m.header.stamp),)
    return (c.stamp_to_ns(m.header.stamp), *(float(m.position[i]) for i in axes))


# What `load_run` keeps of each message (open_bag's `convert`): a few numbers, not the message.
def command_stamped_row(m) -> tuple:
    """(stamp, names, efforts): the torque sent for the state of that stamp."""
    return c.stamp_to_ns(m.header.stamp), tuple(m.name), tuple(np.asarray(m.effort, float).tolist())


ROWS = {
    c.COMMAND_STAMPED: command_stamped_row,
    c.REFERENCE: _pose_row,
    c.EE_POSE_TRUE: _pose_row,
    c.EE_POSE: _pose_row,
    c.JOINT_STATES: _joint_row,
    c.COMMANDS: lambda m: tuple(np.asarray(m.data, float).tolist()),
    c.DIAGNOSTICS: _switching_row,
    c.SIM_STATUS: lambda m: m.data,
    c.CONTROLLER_CONFIG: lambda m: m.data,
    c.HEALTH: c.health_counts,
}


def read_run_rows(path, switching: bool = True, joints: bool = True, workers: int = 1):
    """open_bag of what load_run needs, as ROWS; `workers` processes decode it (see open_bag)."""
    return open_bag(path, lambda available: run_topics(available, switching, joints), convert=ROWS, workers=workers)


def json_docs(rows) -> list:
    """The JSON objects of String rows (/sim/status, /tde/controller_config); a text that is no
    JSON, or JSON but no object (a list, a number), is skipped."""
    docs = []
    for _, text in rows or []:
        try:
            docs.append(c.json_doc(text))
        except ValueError:
            continue
    return docs


def last_recorded(config_rows, key):
    """The last value of `key` the controller's /tde/controller_config recorded (rows of ROWS), or
    None: bags of earlier versions did not record every key."""
    return next(
        (d[key] for d in reversed(json_docs(config_rows)) if isinstance(d, dict) and d.get(key) is not None), None
    )


def controller_robot(rows):
    """The arm the controller ran on (tde_description): its recorded `robot`, else planar2 (what
    bags of earlier versions, which did not record it, ran). ValueError for an unknown one."""
    robot = last_recorded(rows, "robot") or "planar2"
    try:
        return DESCRIPTIONS[robot]
    except ValueError:
        raise ValueError(
            f"the recorded /tde/controller_config has robot {robot!r}; known robots: {', '.join(DESCRIPTIONS)}"
        ) from None


def controller_joints(rows) -> tuple:
    """The joints the controller ran on: its recorded `joints`, else joint1, joint2 (the default,
    and what bags of earlier versions, which did not record them, used). ValueError for recorded
    joints that are not the recorded arm's joint names."""
    joints = last_recorded(rows, "joints") or c.JOINT_NAMES
    robot = controller_robot(rows)
    try:
        return c.validate_joints(joints, robot.n)
    except ValueError:
        raise ValueError(
            f"the recorded /tde/controller_config has joints {joints!r}: not the {robot.name} arm's "
            f"{robot.n} joint names"
        ) from None


def _joint_angles(path, rows, joints) -> np.ndarray:
    """(samples, joints) angles of `joints`, picked by name from each /joint_states row."""
    theta = np.empty((len(rows), len(joints)))
    for i, (_, (_, names, position)) in enumerate(rows):
        try:
            idx = c.name_index(names, joints)
        except ValueError as e:
            raise ValueError(f"{path}: /joint_states message {i}: {e}") from None
        if len(position) != len(names):
            raise ValueError(f"{path}: /joint_states message {i} has {len(names)} names but {len(position)} positions")
        theta[i] = [position[j] for j in idx]
    return theta


def stamps_ns(rows) -> np.ndarray:
    """The header stamps [ns] of ROWS rows, in message order."""
    return np.fromiter((r[0] for _, r in rows), np.int64, len(rows))


def _log_times(rows) -> np.ndarray:
    """The recorder's log times [ns] of rows, in message (= log-time) order."""
    return np.fromiter((log for log, _ in rows), np.int64, len(rows))


def _xy(rows, axes=(0, 1)) -> np.ndarray:
    """(samples, len(axes)) positions on the task `axes` (0, 1, 2 = x, y, z) of pose rows, in
    message order."""
    cols = [1 + a for a in axes]
    return np.array([[r[k] for k in cols] for _, r in rows], float).reshape(-1, len(axes))


# A pose or joint state older than this is not joined to a reference: 5 periods of the 1 kHz loop,
# a few frames of a tracker at 200 Hz or more.
DEFAULT_MAX_AGE_S = 0.005


def max_age_ns(max_age_s) -> int:
    """`max_age_s` as integer nanoseconds; ValueError unless it is a finite number >= 0 of seconds."""
    try:
        age = float(max_age_s)
    except (TypeError, ValueError):
        age = math.nan
    if isinstance(max_age_s, bool) or not (math.isfinite(age) and age >= 0):
        raise ValueError(
            f"max_age_s must be a finite number of seconds >= 0 (0: exact stamps only, "
            f"default {DEFAULT_MAX_AGE_S}), got {max_age_s!r}"
        )
    return round(age * 1e9)


def latest_at_or_before(stamps, sample_stamps, max_age: int) -> np.ndarray:
    """For each of the sorted `stamps`, the index of the latest of `sample_stamps` stamped at or
    before it and at most `max_age` ns older (of equal stamps the first, as np.intersect1d took),
    else -1. An exact stamp is the latest at or before, so a bag with equal stamps joins as before."""
    unique, first = np.unique(sample_stamps, return_index=True)
    if unique.size == 0:
        return np.full(len(stamps), -1)
    j = np.searchsorted(unique, stamps, side="right") - 1
    found = j >= 0
    found[found] = stamps[found] - unique[j[found]] <= max_age
    return np.where(found, first[np.maximum(j, 0)], -1)


def run_time_origin_ns(ref_stamps, config_rows) -> int:
    """The stamp t is measured from: the controller's own time origin when its config recorded one
    (its x_d(t) then has the same t), else the first reference's stamp when that is wall-clock time
    (tde_core.timebase.is_wall_clock_stamp: a real driver's; so that the default window, t in [10, 20] s, is
    the run's second period), else 0 (simulated time)."""
    recorded = last_recorded(config_rows, "time_origin_ns")
    if recorded is not None:
        if isinstance(recorded, bool) or not isinstance(recorded, int) or not 0 <= recorded < 2**63:
            raise ValueError(
                f"the recorded /tde/controller_config has time_origin_ns {recorded!r}: not a stamp in nanoseconds"
            )
        return recorded
    first = int(ref_stamps[0]) if ref_stamps.size else 0
    return first if is_wall_clock_stamp(first) else 0


def torque_of_reference(refs, commands, joints: int = 2) -> np.ndarray:
    """(len(refs), joints): the torque answering each reference, NaN where none did. The controller
    publishes a reference, then its command, from one thread (Controller.compute), and safe commands
    (watchdog, rejected input) without a reference; so the command answering reference i is the
    first the recorder logged at or after reference i and before reference i + 1."""
    tau = np.full((len(refs), joints), np.nan)
    if not commands:
        return tau
    ref_log, cmd_log = _log_times(refs), _log_times(commands)
    j = np.searchsorted(cmd_log, ref_log, side="left")
    next_ref_log = np.append(ref_log[1:], np.iinfo(np.int64).max)
    answered = j < len(commands)
    answered[answered] = cmd_log[j[answered]] < next_ref_log[answered]
    for i in np.flatnonzero(answered).tolist():
        data = commands[j[i]][1]
        if len(data) == joints:
            tau[i] = data
    return tau


def sent_torques(rows, joints) -> dict:
    """{stamp ns: the torque the controller sent for the state of that stamp, in `joints` order}
    from /tde/command_stamped rows (command_stamped_row); a row without those joints is left out."""
    sent = {}
    for _, (stamp, names, effort) in rows:
        try:
            sent[stamp] = [effort[names.index(j)] for j in joints]
        except (ValueError, IndexError):
            continue
    return sent


def torque_by_stamp(stamps, rows, joints) -> np.ndarray:
    """(len(stamps), len(joints)): sent_torques at each stamp, NaN where the controller sent none."""
    tau = np.full((len(stamps), len(joints)), np.nan)
    sent = sent_torques(rows, joints)
    for i, s in enumerate(stamps.tolist()):
        if s in sent:
            tau[i] = sent[s]
    return tau


def load_run(path, contents: BagContents | None = None, max_age_s: float = DEFAULT_MAX_AGE_S) -> BagRun:
    """The run of a bag; `contents` (from read_run_rows) if already read. A reference is left out
    when no pose (or, when read, no joint state) is stamped at it or up to `max_age_s` before it."""
    max_age = max_age_ns(max_age_s)
    contents = contents or read_run_rows(path)
    msgs, counts = contents.messages, contents.counts
    missing = [t for t in (c.REFERENCE,) if not msgs.get(t)]
    x_topic = c.EE_POSE_TRUE if msgs.get(c.EE_POSE_TRUE) else c.EE_POSE
    if not msgs.get(x_topic):
        missing.append(f"{c.EE_POSE_TRUE} or {c.EE_POSE}")
    if missing:
        held = ", ".join(f"{t} ({n})" for t, n in sorted(counts.items())) or "no topic"
        raise ValueError(
            f"{path}: bag lacks the topic(s) needed for scoring: {', '.join(missing)}; its topics (messages): {held}"
        )
    refs = msgs[c.REFERENCE]
    stamps, i_ref = np.unique(stamps_ns(refs), return_index=True)  # each stamp once: its first reference
    t0_ns = run_time_origin_ns(stamps, msgs.get(c.CONTROLLER_CONFIG))
    i_pose = latest_at_or_before(stamps, stamps_ns(msgs[x_topic]), max_age)
    joined = i_pose >= 0
    theta = None
    if c.JOINT_STATES in msgs:
        js = msgs[c.JOINT_STATES]
        i_js = latest_at_or_before(stamps, stamps_ns(js), max_age)
        joined &= i_js >= 0
        joints = controller_joints(msgs.get(c.CONTROLLER_CONFIG))
        theta = _joint_angles(path, [js[i] for i in i_js[joined]], joints)
    stamps, i_ref, i_pose = stamps[joined], i_ref[joined], i_pose[joined]
    t = (stamps - t0_ns).astype(float) / 1e9
    robot = controller_robot(msgs.get(c.CONTROLLER_CONFIG))
    x_d, x = _xy(refs, robot.task_axes)[i_ref], _xy(msgs[x_topic], robot.task_axes)[i_pose]
    if msgs.get(c.COMMAND_STAMPED):  # paired by the state's stamp
        tau, tau_source = (
            torque_by_stamp(stamps, msgs[c.COMMAND_STAMPED], controller_joints(msgs.get(c.CONTROLLER_CONFIG))),
            c.COMMAND_STAMPED,
        )
    else:  # a bag from before the stamped command: by log order
        tau, tau_source = torque_of_reference(refs, msgs.get(c.COMMANDS, []), robot.n)[i_ref], c.COMMANDS
    diag = {r[0]: r[1:] for _, r in msgs.get(c.DIAGNOSTICS, [])}
    switching = None
    sw_axes = len(next(iter(diag.values()))) if diag else 0
    if sw_axes >= 2 and stamps.size and all(len(diag.get(s, ())) == sw_axes for s in stamps.tolist()):
        switching = np.array([diag[s] for s in stamps.tolist()], float)
    return BagRun(str(path), t, x_d, x, x_topic, theta, tau, switching, counts, t0_ns, tau_source)

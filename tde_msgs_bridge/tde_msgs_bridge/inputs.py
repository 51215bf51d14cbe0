"""How the controller takes its inputs, in the ROS node and in offline replay alike: /joint_states
and /ee_pose messages (rclpy's or rosbags' classes, which have the same fields) are checked
(contract.joint_state_arrays, contract.pose_xy), paired by `sync` and handed on as one state."""

from __future__ import annotations

from . import contract as c

UNMATCHED_KEPT = 100  # unmatched states or poses kept for pairing, newest
SYNCS = ("exact", "latest")  # how a state and a pose are paired (InputPairing's `sync`)


class InputPairing:
    def __init__(
        self,
        joints,
        needs_pose: bool,
        sync: str,
        compute,
        reject,
        pose_max_age_s: float = 0.1,
        unmatched=None,
        max_joints: int = c.MAX_JOINTS,
        task_axes: tuple = (0, 1),
    ):
        """`compute(stamp, theta, dtheta, effort, xy, pose_ns)` gets each state with its pose and
        the pose's stamp (both None when the law needs none); `reject(exc)` each message that cannot
        be used. `sync`: `exact` pairs a state and a pose by stamp; `latest` takes the newest pose
        (a tracker at another rate), and rejects a state when that pose is stamped over
        `pose_max_age_s` before or after it (a tracker that stopped must not leave the law on a
        frozen x, nor a pose of the run before pass for the new run's). `unmatched(ns)`, if given,
        hears of each state dropped unanswered because no pose of its stamp came (exact). A state
        with more than `max_joints` names is rejected before any other work. `task_axes`: the
        pose's coordinates the law takes (contract.pose_xy)."""
        self.joints, self.needs_pose, self.sync = tuple(joints), needs_pose, sync
        self.compute, self.reject, self.unmatched = compute, reject, unmatched
        self.pose_max_age_ns = round(float(pose_max_age_s) * 1e9)
        self.max_joints = int(max_joints)
        self.task_axes = tuple(task_axes)
        self.poses = {}  # stamp ns -> xy
        self.states = {}  # stamp ns -> (stamp, theta, dtheta, effort)
        self.latest_pose, self.latest_pose_ns = None, None

    def on_pose(self, msg) -> None:
        try:
            xy = c.pose_xy(msg, self.task_axes)
        except ValueError as exc:
            self.reject(exc)
            return
        ns = c.stamp_to_ns(msg.header.stamp)
        self.latest_pose, self.latest_pose_ns = xy, ns
        self.poses[ns] = xy
        if ns in self.states:
            self.compute(*self.states.pop(ns), xy, ns)

    def on_joint_state(self, msg) -> None:
        try:
            theta, dtheta, effort = c.joint_state_arrays(msg, self.joints, self.max_joints)
        except ValueError as exc:
            self.reject(exc)
            return
        ns = c.stamp_to_ns(msg.header.stamp)
        state = (msg.header.stamp, theta, dtheta, effort)
        if not self.needs_pose:
            self.compute(*state, None, None)
        elif self.sync == "latest":
            if self.latest_pose is None:
                return
            if abs(ns - self.latest_pose_ns) > self.pose_max_age_ns:
                self.reject(
                    ValueError(
                        f"the newest {c.EE_POSE} is stamped {(self.latest_pose_ns - ns) / 1e9:+.3f} s "
                        f"from the state (pose_max_age_s = {self.pose_max_age_ns / 1e9} s)"
                    )
                )
                return
            self.compute(*state, self.latest_pose, self.latest_pose_ns)
        elif ns in self.poses:
            self.compute(*state, self.poses.pop(ns), ns)
        else:
            self.states[ns] = state
        while len(self.poses) > UNMATCHED_KEPT:  # forget unmatched old entries
            self.poses.pop(next(iter(self.poses)))
        while len(self.states) > UNMATCHED_KEPT:
            dropped = next(iter(self.states))
            self.states.pop(dropped)
            if self.unmatched is not None:
                self.unmatched(dropped)

    def forget_unmatched(self, stamp_ns: int | None = None) -> None:
        """A new run (time went back) from the state stamped `stamp_ns`: the unmatched states and
        poses of the run before, and its newest pose, would pair with the new run's, whose stamps
        come again. The newest pose stays when it is within pose_max_age_s of that state: the new
        run's own, which the state has just been paired with (sync latest), and which serves
        the states to come until the tracker's next."""
        self.states.clear()
        self.poses.clear()
        if (
            stamp_ns is None
            or self.latest_pose_ns is None
            or abs(stamp_ns - self.latest_pose_ns) > self.pose_max_age_ns
        ):
            self.latest_pose, self.latest_pose_ns = None, None

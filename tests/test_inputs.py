"""tde_msgs_bridge.inputs.InputPairing: the controller's input checks and pairing (ROS-free: the
messages here are stand-ins with the fields of rclpy's and rosbags' classes)."""

from types import SimpleNamespace as NS

import pytest

from tde_msgs_bridge.inputs import UNMATCHED_KEPT, InputPairing


def _stamp(ns):
    return NS(sec=ns // 10**9, nanosec=ns % 10**9)


def js(ns, names=("joint1", "joint2"), position=(0.1, 0.2)):
    return NS(
        header=NS(stamp=_stamp(ns)), name=list(names), position=list(position), velocity=[0.0, 0.0], effort=[0.0, 0.0]
    )


def pose(ns, x=1.5, y=0.5):
    return NS(header=NS(stamp=_stamp(ns)), pose=NS(position=NS(x=x, y=y, z=0.0)))


class Sink:
    def __init__(self):
        self.computed, self.rejected, self.unmatched, self.pose_stamps = [], [], [], []

    def pairing(self, sync="exact", **kw):
        return InputPairing(
            ("joint1", "joint2"),
            True,
            sync,
            lambda stamp, *rest: (
                self.computed.append((stamp.sec * 10**9 + stamp.nanosec, rest[-2].tolist()))
                or self.pose_stamps.append(rest[-1])
            ),
            self.rejected.append,
            unmatched=self.unmatched.append,
            **kw,
        )


def test_exact_pairs_a_state_and_a_pose_by_stamp_in_either_order():
    sink = Sink()
    p = sink.pairing()
    p.on_pose(pose(1_000_000, 1.0))
    p.on_joint_state(js(1_000_000))
    p.on_joint_state(js(2_000_000))
    p.on_pose(pose(3_000_000, 3.0))  # no state of that stamp: kept
    p.on_pose(pose(2_000_000, 2.0))
    assert sink.computed == [(1_000_000, [1.0, 0.5]), (2_000_000, [2.0, 0.5])] and not sink.rejected


def test_latest_rejects_a_state_whose_newest_pose_is_too_old():
    sink = Sink()
    p = sink.pairing("latest", pose_max_age_s=0.05)
    p.on_joint_state(js(0))  # no pose yet: nothing
    p.on_pose(pose(0, 1.0))
    p.on_joint_state(js(50_000_000))  # 50 ms: still fresh
    p.on_joint_state(js(50_000_001))
    assert sink.computed == [(50_000_000, [1.0, 0.5])]
    assert sink.pose_stamps == [0]  # the pose's own stamp goes on with it (its velocity difference)
    assert len(sink.rejected) == 1 and "is stamped -0.050 s from the state (pose_max_age_s = 0.05 s)" in str(
        sink.rejected[0]
    )
    p.on_joint_state(js(0))  # a new run's first state: the pose stamped 0 s is fine...
    p.on_pose(pose(20 * 10**9, 2.0))  # ...but not one from 20 s after it
    p.on_joint_state(js(1_000_000))
    assert len(sink.computed) == 2 and "is stamped +19.999 s from the state" in str(sink.rejected[-1])
    p.forget_unmatched()  # a new run: the newest pose is the run before's
    p.on_joint_state(js(2_000_000))
    assert len(sink.computed) == 2 and len(sink.rejected) == 2


def test_states_without_their_pose_are_reported_once_dropped():
    sink = Sink()
    p = sink.pairing()
    for k in range(UNMATCHED_KEPT + 2):
        p.on_joint_state(js(k * 1_000_000))
    assert sink.unmatched == [0, 1_000_000] and not sink.computed
    p.forget_unmatched()
    p.on_pose(pose(5_000_000))  # the state of that stamp was forgotten
    assert not sink.computed


@pytest.mark.parametrize(
    "message, text",
    [
        (js(0, names=("joint1", "wrist")), "lacks joint(s) ['joint2']"),
        (js(0, position=(float("nan"), 0.0)), "non-finite joint state"),
        (pose(0, x=float("inf")), "non-finite end-effector position"),
    ],
)
def test_bad_messages_are_rejected_with_the_reason(message, text):
    sink = Sink()
    p = sink.pairing()
    (p.on_pose if hasattr(message, "pose") else p.on_joint_state)(message)
    assert len(sink.rejected) == 1 and text in str(sink.rejected[0]) and not sink.computed


def test_latest_keeps_the_new_runs_own_pose_across_the_restart():
    """Found by review: a new run (time went back) made the controller forget the unmatched
    inputs after its first state had paired with the new run's pose, and that pose went too: the
    states until the tracker's next pose were dropped without an answer. A pose within
    pose_max_age_s of the state that restarted stays; the old run's newest pose does not."""
    sink = Sink()
    p = sink.pairing("latest")
    p.on_pose(pose(5_000_000_000))
    p.on_joint_state(js(5_000_000_000))
    p.on_pose(pose(0))
    p.on_joint_state(js(0))  # the new run's first state: the controller restarts on it
    p.forget_unmatched(0)
    for k in range(1, 5):
        p.on_joint_state(js(k * 1_000_000))
    assert [ns for ns, _ in sink.computed] == [5_000_000_000, 0, 1_000_000, 2_000_000, 3_000_000, 4_000_000]
    p.forget_unmatched(10_000_000_000)  # a restart far from the newest pose: it is the old run's
    p.on_joint_state(js(10_000_000_000))
    assert len(sink.computed) == 6 and not sink.rejected

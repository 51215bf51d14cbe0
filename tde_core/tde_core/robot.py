"""Kinematics and rigid-body dynamics of a URDF arm, by Pinocchio.

The n-joint counterpart of `kinematics` (the paper's two-link closed form): the end-effector
position x = h(theta) (eq 3), its Jacobian J with dx = J dtheta (eq 5), and the drift term
Jdot dtheta of ddx = J ddtheta + Jdot dtheta (eq 6), for the task axes the arm is controlled in;
also M(theta) and C(theta, dtheta) dtheta + G(theta) of eq 1 (friction aside).

Pinocchio's style: `RobotKinematics` holds the static `pin.Model` (`model`) beside the data it
computes into (`data`, mutable, owned by the instance: one instance per thread). `import tde_core`
does not load Pinocchio; importing this module does.

Estimated kinematics (the paper's case 1 for any arm): `length_scale` multiplies the translation
of each link's outgoing placement, that is the origin of the next joint in the link's frame (and,
for the link that carries `ee_frame`, the frame's placement). For the paper's arm,
``length_scale=(1.2, 1.3 / 1.2)`` moves joint 2 from l1 = 1.0 to 1.2 m along link 1 and the
end-effector from 1.2 to 1.3 m along link 2: the controllers' estimate l = (1.2, 1.3) of section
4.1. The inertias stay where the URDF puts them in their link frames, so the dynamics of a
scaled model are those of the same bodies on moved joints.

Frames: positions and Jacobians are in the world frame of the URDF's root link (Pinocchio's
LOCAL_WORLD_ALIGNED: the frame's origin, the world's axes); the task space keeps the rows
`task_axes` of them (0, 1, 2 = x, y, z).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

import tde_description

from .jit import njit
from .validation import require_vector

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def urdf_links(urdf_text: str) -> tuple[str, ...]:
    """The link names of a URDF, in file order (ValueError naming the fault if it is no URDF)."""
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        raise ValueError(f"urdf_text is not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise ValueError(f"urdf_text must have a <robot> root element, got <{root.tag}>")
    return tuple(link.get("name") for link in root.iter("link"))


def require_ee_frame(urdf_text: str, ee_frame: str) -> None:
    """ValueError naming the URDF's links unless `ee_frame` is one of them."""
    links = urdf_links(urdf_text)
    if ee_frame not in links:
        raise ValueError(f"unknown ee_frame {ee_frame!r}: the URDF's links are {', '.join(links)}")


def tip_link(urdf_text: str) -> str:
    """The link of a serial URDF that is no joint's parent: its tip, the default end effector of a
    URDF that comes without one (a real arm's robot_description). ValueError naming the tips when
    the URDF branches."""
    links = urdf_links(urdf_text)  # a ValueError if it is no URDF
    joints = ET.fromstring(urdf_text).iter("joint")
    parents = {j.find("parent").get("link") for j in joints if j.find("parent") is not None}
    tips = [link for link in links if link not in parents]
    if len(tips) != 1:
        raise ValueError(f"the URDF has {len(tips)} tip links ({', '.join(tips)}): name the end effector's link")
    return tips[0]


def _task_axes(task_axes: Sequence[int]) -> tuple[int, ...]:
    try:
        axes = tuple(int(a) for a in task_axes)
        ok = len(axes) > 0 and all(a in (0, 1, 2) and a == b for a, b in zip(axes, task_axes))
    except (TypeError, ValueError):
        ok = False
    if not ok or len(set(axes)) != len(axes):
        raise ValueError(f"task_axes must be distinct world axes among 0, 1, 2 (x, y, z), got {task_axes!r}")
    return axes


class RobotKinematics:
    """Forward kinematics, Jacobian and dynamics of the arm in `urdf_text`, at `ee_frame`.

    urdf_text: the URDF (revolute or prismatic joints: one coordinate each); ee_frame: the link
    whose origin is the controlled point; task_axes: the world axes kept (planar arms (0, 1),
    spatial ones (0, 1, 2)); length_scale: one factor per link, n of them (a scalar: all alike),
    default 1 (see the module docstring); gravity: the world's gravity vector [m/s^2], default
    (0, 0, -9.81).

    Attributes: model, data (Pinocchio's), n (joints), m (task axes), joint_names (the order of
    q: base to tip), ee_frame, frame_id, task_axes, length_scale, gravity.
    """

    def __init__(
        self,
        urdf_text: str,
        ee_frame: str,
        task_axes: Sequence[int],
        length_scale: ArrayLike | None = None,
        gravity: ArrayLike | None = None,
    ) -> None:
        require_ee_frame(urdf_text, ee_frame)
        self.task_axes = _task_axes(task_axes)
        model = pin.buildModelFromXML(urdf_text)
        joints = [model.joints[j] for j in range(1, model.njoints)]
        odd = [model.names[j + 1] for j, jm in enumerate(joints) if (jm.nq, jm.nv) != (1, 1)]
        if odd:
            raise ValueError(
                f"joints {', '.join(odd)} have more than one coordinate (a continuous joint, say): "
                "the URDF's movable joints must be revolute or prismatic"
            )
        self.n = model.nv
        self.m = len(self.task_axes)
        self.joint_names = tuple(model.names[1:])
        self.ee_frame = ee_frame
        self.frame_id = model.getFrameId(ee_frame, pin.FrameType.BODY)
        scale = np.ones(self.n) if length_scale is None else length_scale
        self.length_scale = require_vector("length_scale", scale, self.n, positive=True)
        self.gravity = require_vector("gravity", (0.0, 0.0, -9.81) if gravity is None else gravity, 3)
        _scale_links(model, self.length_scale)
        # the placements a length scale moves (set_length_scale): the joints' with a parent link and
        # a non-zero offset, and the ee frame's; for each its link, its URDF translation and a
        # numpy view of the translation inside the model, written in place (valid while the model
        # lives and gains no joints or frames)
        unscaled = 1.0 / self.length_scale
        moved = [
            (model.parents[j] - 1, model.jointPlacements[j])
            for j in range(1, model.njoints)
            if model.parents[j] > 0 and np.any(model.jointPlacements[j].translation != 0.0)
        ]
        ee = model.frames[self.frame_id]
        if ee.parentJoint > 0:
            moved.append((ee.parentJoint - 1, ee.placement))
        self._moved_views = tuple(placement.translation for _, placement in moved)
        self._moved_links = np.array([link for link, _ in moved], dtype=np.int64)
        self._moved_unscaled = np.array(
            [placement.translation * unscaled[link] for link, placement in moved], dtype=float
        ).reshape(len(moved), 3)
        model.gravity.linear = self.gravity
        self.model = model
        self.data = model.createData()
        self._rows = (
            slice(self.task_axes[0], self.task_axes[-1] + 1) if _contiguous(self.task_axes) else list(self.task_axes)
        )
        self._zero = np.zeros(self.n)

    def _q(self, name: str, value: ArrayLike) -> np.ndarray:
        return require_vector(name, value, self.n)

    def position(self, q: ArrayLike) -> np.ndarray:
        """x = h(theta), eq 3: the ee frame's origin on the task axes, (m,)."""
        q = self._q("q", q)
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.frame_id).translation[self._rows].copy()

    def chain_points(self, q: ArrayLike) -> np.ndarray:
        """The arm as a polyline, (n + 2, 3) world positions [m]: the root's origin, each joint's
        origin from the base to the tip, and the ee frame's origin (what a drawing of the arm
        joins: tde_viz's markers, tde_analysis's animation). All three axes, whatever task_axes."""
        q = self._q("q", q)
        pin.forwardKinematics(self.model, self.data, q)
        ee = pin.updateFramePlacement(self.model, self.data, self.frame_id).translation
        joints = [self.data.oMi[j].translation for j in range(1, self.model.njoints)]
        return np.array([np.zeros(3), *joints, ee])

    def jacobian(self, q: ArrayLike) -> np.ndarray:
        """J(theta) of eq 5 (dx = J dtheta): the ee frame's linear Jacobian (LOCAL_WORLD_ALIGNED)
        on the task axes, (m, n)."""
        q = self._q("q", q)
        return pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, LWA)[self._rows].copy()

    def update(
        self, q: np.ndarray, dq: np.ndarray, x_out: np.ndarray | None, J_out: np.ndarray, jdq_out: np.ndarray
    ) -> None:
        """Fill x_out (m,) with h(q) (eq 3; skipped when x_out is None), J_out (m, n) with J(q)
        (eq 5) and jdq_out (m,) with Jdot(q, dq) dq (eq 6: ddx = J ddq + Jdot dq), in place, at
        one forward-kinematics pass.

        Jdot dq is the ee frame's classical (not spatial) linear acceleration at ddq = 0, what
        `pin.getFrameClassicalAcceleration` gives after `pin.forwardKinematics(model, data, q,
        dq, 0)`: the Coriolis and centripetal part of the point's acceleration.

        The control loop's fast path: q and dq must be float arrays of shape (n,) (not checked;
        `position` and `jacobian` check theirs). Four or five Pinocchio calls: forward kinematics
        (positions, velocities, accelerations at once), the joint Jacobians from its placements,
        the frame's Jacobian and its classical acceleration (each places the frame itself), and
        the frame's placement for x. Measured on the Panda (n = 7, m = 3; pin 4.1.0, this
        project's 2-core machine): 4.2 us a call with x in the quietest runs, 5 to 8 us on busier
        days.
        """
        model, data, fid = self.model, self.data, self.frame_id
        pin.forwardKinematics(model, data, q, dq, self._zero)
        pin.computeJointJacobians(model, data)
        if x_out is not None:
            x_out[:] = pin.updateFramePlacement(model, data, fid).translation[self._rows]
        J_out[:] = pin.getFrameJacobian(model, data, fid, LWA)[self._rows]
        jdq_out[:] = pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear[self._rows]

    def set_length_scale(self, length_scale: np.ndarray) -> None:
        """Scale the links anew from the URDF's lengths (an estimate that varies in time: the
        paper's case 1). Only what `update`, `position` and `jacobian` use moves: the joints'
        placements and the ee frame's (other frames keep the scale the model was built with).
        The control loop's fast path: length_scale must be a float array of shape (n,) (not
        checked), which `scale_translations` writes into the moved placements in place (5 on the
        Panda)."""
        if self._moved_views:
            scale_translations(self._moved_views, self._moved_unscaled, self._moved_links, length_scale)
        self.length_scale = length_scale

    def mass_matrix(self, q: ArrayLike) -> np.ndarray:
        """M(theta) of eq 1, (n, n), symmetric (Pinocchio's CRBA)."""
        q = self._q("q", q)
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def nonlinear_effects(self, q: ArrayLike, dq: ArrayLike) -> np.ndarray:
        """C(theta, dtheta) dtheta + G(theta) of eq 1, (n,) (friction is not in it)."""
        return pin.nonLinearEffects(self.model, self.data, self._q("q", q), self._q("dq", dq)).copy()

    def gravity_torque(self, q: ArrayLike) -> np.ndarray:
        """G(theta) of eq 1, (n,): the torque that holds the arm still at q."""
        return pin.computeGeneralizedGravity(self.model, self.data, self._q("q", q)).copy()


@njit
def scale_translations(views: tuple, unscaled: np.ndarray, links: np.ndarray, length_scale: np.ndarray) -> None:
    """views[j][:] = unscaled[j] * length_scale[links[j]] for each placement j that a length scale
    moves (RobotKinematics.set_length_scale): views are the placements' translations (3,) inside
    Pinocchio's model, unscaled their URDF translations (J, 3)."""
    for j in range(len(views)):
        view, factor = views[j], length_scale[links[j]]
        for i in range(3):
            view[i] = unscaled[j, i] * factor


def _contiguous(axes: tuple[int, ...]) -> bool:
    return list(axes) == list(range(axes[0], axes[0] + len(axes)))


def _scale_links(model: pin.Model, length_scale: np.ndarray) -> None:
    """Multiply the translation of link k's outgoing placements by length_scale[k - 1]: the
    placement of every joint whose parent is joint k, and of every frame on joint k (the ee
    frame; link frames sit at their joint's origin, so scaling leaves them). The root's
    outgoing placement (joint 1's origin) is the base's, not a link's, and is kept."""
    if np.all(length_scale == 1.0):
        return
    for j in range(1, model.njoints):
        parent = model.parents[j]
        if parent > 0:
            placement = model.jointPlacements[j]
            placement.translation = placement.translation * length_scale[parent - 1]
            model.jointPlacements[j] = placement
    for f in range(model.nframes):
        frame = model.frames[f]
        if frame.parentJoint > 0:
            placement = frame.placement
            placement.translation = placement.translation * length_scale[frame.parentJoint - 1]
            frame.placement = placement
            model.frames[f] = frame


def robot_kinematics(robot: str, length_scale: ArrayLike | None = None) -> RobotKinematics:
    """RobotKinematics of a robot of tde_description (its URDF, ee frame, task axes and gravity).

    An unknown robot raises a ValueError naming the valid ones."""
    d = tde_description.DESCRIPTIONS[robot]
    return RobotKinematics(tde_description.urdf_text(robot), d.ee_frame, d.task_axes, length_scale, d.gravity)

"""tde_description: the robot descriptions of the project, URDF files and a table of what a
controller needs besides them.

The URDF files are mesh-free (boxes, cylinders) and self-contained: nothing is downloaded and no
ROS package path is resolved. Each cites its sources in a comment at its top.

- ``planar2``: the paper's two-link arm (Liang, Wan & Zhang 2017, section 4.1, Table 1).
- ``planar3``: a redundant three-link planar arm designed for this project.
- ``ur5e``: Universal Robots' UR5e (UR's DH parameters and dynamics).
- ``panda``: Franka Emika's Panda (Franka's modified DH table; Gaz et al. 2019's identified
  dynamics).

The files are package data, found with importlib.resources (`urdf_path`, `urdf_text`), and are
installed to ``share/tde_description/urdf/`` as well, the ROS convention. The package is plain
Python (no ROS, no numpy): tde_core builds its kinematics and physics from it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping
from importlib import resources
from pathlib import Path

ROBOTS = ("planar2", "planar3", "ur5e", "panda")
G = 9.81  # [m/s^2], the paper's (tde_core.model.ArmModel.g), for every robot alike


@dataclasses.dataclass(frozen=True)
class RobotDescription:
    """What a controller needs of a robot besides its URDF.

    name: the key in ROBOTS (and the URDF's file name); ee_frame: the URDF link whose origin is
    the controlled point; task_axes: the world axes the task space keeps (0, 1, 2 = x, y, z: the
    planar arms' (0, 1) is the plane); gravity: the world's gravity vector [m/s^2] (a URDF has
    none); home: a well-conditioned posture away from singularities and joint limits [rad], in
    joint_names' order; joint_names: the URDF's actuated joints from the base to the tip (the
    order of Pinocchio's q, and of MuJoCo's after tde_core.mujoco_engine maps it).
    """

    name: str
    ee_frame: str
    task_axes: tuple[int, ...]
    gravity: tuple[float, float, float]
    home: tuple[float, ...]
    joint_names: tuple[str, ...]

    @property
    def n(self) -> int:
        """The number of joints."""
        return len(self.joint_names)

    @property
    def m(self) -> int:
        """The task space's dimension."""
        return len(self.task_axes)


class UnknownRobot(KeyError, ValueError):
    """A robot name that is not in ROBOTS: a ValueError (a bad argument) and, for DESCRIPTIONS'
    mapping protocol, a KeyError."""

    def __init__(self, robot: object) -> None:
        super().__init__(f"unknown robot {robot!r}: valid robots are {', '.join(ROBOTS)}")

    def __str__(self) -> str:
        return str(self.args[0])


class _Table(Mapping):
    """A read-only mapping robot -> RobotDescription whose unknown keys raise UnknownRobot."""

    def __init__(self, entries: dict[str, RobotDescription]) -> None:
        self._entries = dict(entries)

    def __getitem__(self, robot: str) -> RobotDescription:
        try:
            return self._entries[robot]
        except (KeyError, TypeError):
            raise UnknownRobot(robot) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"DESCRIPTIONS({self._entries!r})"


_PLANAR_GRAVITY = (0.0, -G, 0.0)  # the paper's vertical plane: y up
_SPATIAL_GRAVITY = (0.0, 0.0, -G)

DESCRIPTIONS = _Table(
    {
        # home: the end-effector on the centre (1, 1) of the paper's circle (eq 45), elbow up
        # (theta2 < 0, as the project's inverse kinematics calls it).
        "planar2": RobotDescription(
            name="planar2",
            ee_frame="ee",
            task_axes=(0, 1),
            gravity=_PLANAR_GRAVITY,
            home=(1.7719812392211276, -1.7551725178308617),
            joint_names=("joint1", "joint2"),
        ),
        # home: the end-effector on (1, 1) with link 3 along +x (the wrist at (0.4, 1.0)), elbow up.
        "planar3": RobotDescription(
            name="planar3",
            ee_frame="ee",
            task_axes=(0, 1),
            gravity=_PLANAR_GRAVITY,
            home=(1.977757084501568, -1.8754889808102941, -0.10226810369127382),
            joint_names=("joint1", "joint2", "joint3"),
        ),
        # home: UR's upright "home" with the elbow up: upper arm vertical, forearm horizontal, wrist 2
        # at -pi/2 (far from the wrist singularity at 0); tool0 at (-0.49, -0.13, 0.49) m.
        "ur5e": RobotDescription(
            name="ur5e",
            ee_frame="tool0",
            task_axes=(0, 1, 2),
            gravity=_SPATIAL_GRAVITY,
            home=(0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0),
            joint_names=(
                "shoulder_pan_joint",
                "shoulder_lift_joint",
                "elbow_joint",
                "wrist_1_joint",
                "wrist_2_joint",
                "wrist_3_joint",
            ),
        ),
        # home: Franka's "ready" pose (libfranka's examples, franka_ros); the flange at (0.31, 0, 0.59) m.
        "panda": RobotDescription(
            name="panda",
            ee_frame="panda_ee",
            task_axes=(0, 1, 2),
            gravity=_SPATIAL_GRAVITY,
            home=(0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4),
            joint_names=tuple(f"panda_joint{i}" for i in range(1, 8)),
        ),
    }
)


def description(robot: str) -> RobotDescription:
    """DESCRIPTIONS[robot]: an unknown robot raises UnknownRobot, a ValueError naming the valid ones."""
    return DESCRIPTIONS[robot]


def urdf_path(robot: str) -> Path:
    """The path of `robot`'s URDF file (package data of this package)."""
    description(robot)
    path = resources.files(__name__) / "urdf" / f"{robot}.urdf"
    return Path(str(path))


def urdf_text(robot: str) -> str:
    """The text of `robot`'s URDF file."""
    return urdf_path(robot).read_text(encoding="utf-8")

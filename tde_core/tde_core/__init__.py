"""tde_core: the ROS-free library of the TDE task-space control project.

Arm model and dynamics (eqs 1, 42-44), kinematics, trajectories (eq 45),
TDE control laws (eqs 11-34, 46-47), scenarios, metrics and the in-process
closed loop. It never imports rclpy.
"""
from .integrator import DEFAULT_SUBSTEPS, ArmState, rk4_step
from .kinematics import forward_kinematics, inverse_kinematics, jacobian, jacobian_dot
from .model import (ArmModel, coriolis, coriolis_vector, forward_dynamics, friction, gravity, inverse_dynamics,
                    kinetic_energy, mass_matrix, potential_energy)
from .trajectory import Circle, circle, joint_reference

__all__ = [
    "ArmModel", "ArmState", "Circle", "DEFAULT_SUBSTEPS", "circle", "coriolis", "coriolis_vector",
    "forward_dynamics", "forward_kinematics", "friction", "gravity", "inverse_dynamics", "inverse_kinematics",
    "jacobian", "jacobian_dot", "joint_reference", "kinetic_energy", "mass_matrix", "potential_energy", "rk4_step",
]

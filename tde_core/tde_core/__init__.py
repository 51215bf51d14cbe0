"""tde_core: the ROS-free library of the TDE task-space control project.

Arm model and dynamics (eqs 1, 42-44), kinematics, trajectories (eq 45),
TDE control laws (eqs 11-34, 46-47), scenarios, metrics and the in-process
closed loop. It never imports rclpy.

The names below load their module on first use, so a tool that needs only
`tde_core.metrics` (tde-score) does not pay for the compiled kernels' import.
"""

import importlib

_EXPORTS = {
    "integrator": ("DEFAULT_SUBSTEPS", "ArmState", "rk4_step"),
    "kinematics": ("forward_kinematics", "inverse_kinematics", "jacobian", "jacobian_dot"),
    "model": (
        "ArmModel",
        "coriolis",
        "coriolis_vector",
        "forward_dynamics",
        "friction",
        "gravity",
        "inverse_dynamics",
        "kinetic_energy",
        "mass_matrix",
        "potential_energy",
    ),
    "trajectory": ("Circle", "circle", "joint_reference"),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}
__all__ = sorted(_MODULE_OF)


def __getattr__(name):
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'tde_core' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))

"""Where the error is measured: joint space (controller 1, eq 46) or task
space (controllers 2 and 3, eqs 15 and 22).

A space turns a measurement into the tracking error e, its rate de and the
reference acceleration, and maps a commanded acceleration of its own space to
joint space. Kinematics use the *estimated* link lengths (paper 4.1).

Task space, dx: `velocity_source="difference"`: backward difference of the
measured x between distinct poses, over the time since x last changed
(captures what the sensor sees, including motion that the estimated kinematics
cannot explain). A tracker slower than the control rate repeats its pose for
several states: those keep the dx of the pose's last change instead of a zero
followed by a spike (docs/paper.md gives the tracking error of both with a
200 Hz pose). With a pose at the control rate every pose is new and this is the
plain backward difference. "jacobian": J_hat(theta) dtheta, for a pose too
noisy or too slow to difference. At the first step the difference has no
history and J_hat dtheta is used.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import njit
from ..kinematics import IK_TOLERANCE, jacobian_dot_kernel, jacobian_kernel
from ..linalg import solve2_kernel
from ..trajectory import joint_reference_kernel
from . import layout as ly

VELOCITY_SOURCES = ("difference", "jacobian")


@njit
def wrap_angle(e: float) -> float:
    """e wrapped into (-pi, pi]; returned unchanged (bit for bit) when it is there already."""
    if -math.pi < e <= math.pi:
        return e
    return math.pi - (math.pi - e) % (2.0 * math.pi)


@njit
def joint_space_errors(
    P: np.ndarray, theta: np.ndarray, dtheta: np.ndarray, ref: np.ndarray, lhat: np.ndarray, O: np.ndarray
) -> bool:
    """e_theta = theta_d - theta with theta_d = IK(x_d) under the estimated lengths (eq 46),
    wrapped into (-pi, pi] (an arm that has turned a full revolution is on its reference), into
    O (E, DE, REF = theta_d, A_REF = ddtheta_d). lhat: the (6,) estimate row (l, dl/dt, d2l/dt2).
    False when x_d is out of reach (O unchanged)."""
    th1, th2, w1, w2, a1, a2, c2 = joint_reference_kernel(
        lhat[0],
        lhat[1],
        lhat[2],
        lhat[3],
        lhat[4],
        lhat[5],
        ref[0],
        ref[1],
        ref[2],
        ref[3],
        ref[4],
        ref[5],
        P[ly.ELBOW_UP] > 0.5,
    )
    if not abs(c2) <= 1.0 + IK_TOLERANCE:
        return False
    O[ly.REF], O[ly.REF + 1] = th1, th2
    O[ly.E], O[ly.E + 1] = wrap_angle(th1 - theta[0]), wrap_angle(th2 - theta[1])
    O[ly.DE], O[ly.DE + 1] = w1 - dtheta[0], w2 - dtheta[1]
    O[ly.A_REF], O[ly.A_REF + 1] = a1, a2
    return True


@njit
def task_space_errors(
    P: np.ndarray,
    D: np.ndarray,
    theta: np.ndarray,
    dtheta: np.ndarray,
    x: np.ndarray,
    tx: float,
    ref: np.ndarray,
    lhat: np.ndarray,
    O: np.ndarray,
) -> None:
    """e = x_d - x with x the measured end-effector position (eq 11) taken at time tx (its stamp;
    the state's time for a pose at the control rate), into O (E, DE, REF = x_d, DX, A_REF = ddx_d).

    velocity_source difference: dx is the difference between distinct poses over their own times,
    so a tracker slower than the control rate, or one whose poses arrive with jitter, gives the
    velocity of its samples; a pose seen again, or one whose time is not after the previous
    one's, keeps the dx of the last change (and x, tx of the previous pose stay the reference of
    the next difference)."""
    if P[ly.VELOCITY_DIFFERENCE] > 0.5 and D[ly.HAS_X_PREV] > 0.5:
        span = tx - D[ly.X_TIME]
        if (x[0] != D[ly.X_PREV] or x[1] != D[ly.X_PREV + 1]) and span > 0.0:
            dx1, dx2 = (x[0] - D[ly.X_PREV]) / span, (x[1] - D[ly.X_PREV + 1]) / span
            D[ly.X_PREV], D[ly.X_PREV + 1], D[ly.X_TIME] = x[0], x[1], tx
            D[ly.DX_HELD], D[ly.DX_HELD + 1] = dx1, dx2
        else:  # the same pose again: its last change's dx
            dx1, dx2 = D[ly.DX_HELD], D[ly.DX_HELD + 1]
    else:
        j11, j12, j21, j22 = jacobian_kernel(lhat[0], lhat[1], theta[0], theta[1])
        dx1, dx2 = j11 * dtheta[0] + j12 * dtheta[1], j21 * dtheta[0] + j22 * dtheta[1]
        D[ly.X_PREV], D[ly.X_PREV + 1], D[ly.X_TIME] = x[0], x[1], tx
        D[ly.DX_HELD], D[ly.DX_HELD + 1], D[ly.HAS_X_PREV] = dx1, dx2, 1.0
    O[ly.REF], O[ly.REF + 1] = ref[0], ref[1]
    O[ly.DX], O[ly.DX + 1] = dx1, dx2
    O[ly.E], O[ly.E + 1] = ref[0] - x[0], ref[1] - x[1]
    O[ly.DE], O[ly.DE + 1] = ref[2] - dx1, ref[3] - dx2
    O[ly.A_REF], O[ly.A_REF + 1] = ref[4], ref[5]


@njit
def task_space_to_joint(
    lhat: np.ndarray, theta: np.ndarray, dtheta: np.ndarray, a1: float, a2: float
) -> tuple[float, float]:
    """J_hat^-1 (a - J_hat_dot dtheta), eqs 6, 15, 22."""
    j11, j12, j21, j22 = jacobian_kernel(lhat[0], lhat[1], theta[0], theta[1])
    k11, k12, k21, k22 = jacobian_dot_kernel(lhat[0], lhat[1], theta[0], theta[1], dtheta[0], dtheta[1])
    return solve2_kernel(
        j11, j12, j21, j22, a1 - (k11 * dtheta[0] + k12 * dtheta[1]), a2 - (k21 * dtheta[0] + k22 * dtheta[1])
    )

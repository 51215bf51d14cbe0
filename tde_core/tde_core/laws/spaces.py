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
def planar_kinematics(
    P: np.ndarray, theta: np.ndarray, dtheta: np.ndarray, ref: np.ndarray, lhat: np.ndarray, kin: np.ndarray
) -> bool:
    """The estimated kinematics of the paper's 2-link arm in closed form, under the estimated
    lengths lhat (the (6,) row l, dl/dt, d2l/dt2), into kin (layout.KIN). Task space: J_hat
    (eq 42) and J_hat_dot dtheta at the measured theta. Joint space: theta_d = IK(x_d) and its
    rates (trajectory.joint_reference_kernel, eq 46). False when x_d is out of reach (joint
    space; kin unchanged)."""
    if P[ly.TASK_SPACE] > 0.5:
        j11, j12, j21, j22 = jacobian_kernel(lhat[0], lhat[1], theta[0], theta[1])
        k11, k12, k21, k22 = jacobian_dot_kernel(lhat[0], lhat[1], theta[0], theta[1], dtheta[0], dtheta[1])
        J = ly.J_HAT
        kin[J], kin[J + 1], kin[J + 2], kin[J + 3] = j11, j12, j21, j22
        kin[ly.JDOT_DTHETA] = k11 * dtheta[0] + k12 * dtheta[1]
        kin[ly.JDOT_DTHETA + 1] = k21 * dtheta[0] + k22 * dtheta[1]
        return True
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
    kin[ly.THETA_D], kin[ly.THETA_D + 1] = th1, th2
    kin[ly.DTHETA_D], kin[ly.DTHETA_D + 1] = w1, w2
    kin[ly.DDTHETA_D], kin[ly.DDTHETA_D + 1] = a1, a2
    return True


@njit
def joint_space_errors(P: np.ndarray, theta: np.ndarray, dtheta: np.ndarray, kin: np.ndarray, O: np.ndarray) -> None:
    """e_theta = theta_d - theta (eq 46), wrapped into (-pi, pi] (an arm that has turned a full
    revolution is on its reference), with theta_d and its rates from kin, into O (E, DE,
    REF = theta_d, A_REF = ddtheta_d)."""
    for i in range(int(P[ly.JOINTS])):
        th_d = kin[ly.THETA_D + i]
        O[ly.REF + i] = th_d
        O[ly.E + i] = wrap_angle(th_d - theta[i])
        O[ly.DE + i] = kin[ly.DTHETA_D + i] - dtheta[i]
        O[ly.A_REF + i] = kin[ly.DDTHETA_D + i]


@njit
def jacobian_times(kin: np.ndarray, n: int, i: int, v: np.ndarray) -> float:
    """Row i of J_hat (kin, row stride n) times v."""
    row = ly.J_HAT + i * n
    total = kin[row] * v[0]
    for j in range(1, n):
        total += kin[row + j] * v[j]
    return total


@njit
def task_space_errors(
    P: np.ndarray,
    D: np.ndarray,
    theta: np.ndarray,
    dtheta: np.ndarray,
    x: np.ndarray,
    tx: float,
    ref: np.ndarray,
    kin: np.ndarray,
    O: np.ndarray,
) -> None:
    """e = x_d - x with x the measured end-effector position (eq 11) taken at time tx (its stamp;
    the state's time for a pose at the control rate), into O (E, DE, REF = x_d, DX, A_REF = ddx_d).
    ref: (3 m,) rows (x_d, dx_d, ddx_d) of the m task axes.

    velocity_source difference: dx is the difference between distinct poses over their own times,
    so a tracker slower than the control rate, or one whose poses arrive with jitter, gives the
    velocity of its samples; a pose seen again, or one whose time is not after the previous
    one's, keeps the dx of the last change (and x, tx of the previous pose stay the reference of
    the next difference). jacobian (and the first step): J_hat dtheta."""
    n, m = int(P[ly.JOINTS]), int(P[ly.AXES])
    if P[ly.VELOCITY_DIFFERENCE] > 0.5 and D[ly.HAS_X_PREV] > 0.5:
        span = tx - D[ly.X_TIME]
        changed = False
        for i in range(m):
            changed = changed or x[i] != D[ly.X_PREV + i]
        if changed and span > 0.0:
            for i in range(m):
                D[ly.DX_HELD + i] = (x[i] - D[ly.X_PREV + i]) / span
                D[ly.X_PREV + i] = x[i]
            D[ly.X_TIME] = tx
        # else the same pose again: its last change's dx
    else:
        for i in range(m):
            D[ly.DX_HELD + i] = jacobian_times(kin, n, i, dtheta)
            D[ly.X_PREV + i] = x[i]
        D[ly.X_TIME], D[ly.HAS_X_PREV] = tx, 1.0
    for i in range(m):
        dx = D[ly.DX_HELD + i]
        O[ly.REF + i] = ref[i]
        O[ly.DX + i] = dx
        O[ly.E + i] = ref[i] - x[i]
        O[ly.DE + i] = ref[m + i] - dx
        O[ly.A_REF + i] = ref[2 * m + i]


@njit
def solve_in_place(A: np.ndarray, b: np.ndarray) -> None:
    """b <- A^-1 b for a small square A (Gaussian elimination with partial pivoting; A is
    overwritten)."""
    k = b.shape[0]
    for c in range(k):
        pivot = c
        for r in range(c + 1, k):
            if abs(A[r, c]) > abs(A[pivot, c]):
                pivot = r
        if pivot != c:
            for j in range(k):
                A[c, j], A[pivot, j] = A[pivot, j], A[c, j]
            b[c], b[pivot] = b[pivot], b[c]
        for r in range(c + 1, k):
            f = A[r, c] / A[c, c]
            for j in range(c, k):
                A[r, j] -= f * A[c, j]
            b[r] -= f * b[c]
    for c in range(k - 1, -1, -1):
        total = b[c]
        for j in range(c + 1, k):
            total -= A[c, j] * b[j]
        b[c] = total / A[c, c]


@njit
def task_space_to_joint(
    P: np.ndarray, kin: np.ndarray, theta: np.ndarray, dtheta: np.ndarray, accel: np.ndarray, out: np.ndarray
) -> None:
    """The joint acceleration for the task acceleration `accel` (m,), into out (n,): eqs 6, 15, 22.

    n = m: J_hat^-1 (a - J_hat_dot dtheta) (Cramer's rule for 2 x 2, the paper's arm).
    n > m (a redundant arm): the damped least-squares inverse J+ = J^T (J J^T + lambda^2 I)^-1 with
    a null-space posture term, ddtheta = J+ (a - J_hat_dot dtheta - J ddtheta_0) + ddtheta_0 with
    ddtheta_0 = k_n (theta_home - theta) - 2 sqrt(k_n) dtheta, so the self-motion settles at the
    posture of its manifold nearest home instead of drifting (it leaves the task acceleration
    unchanged when lambda = 0). The posture error is not wrapped, unlike eq 46's joint errors: a
    joint a turn away from home is pulled back that turn, away from the limits of a multi-turn
    joint (a UR wrist's +-2 pi), rather than on to them."""
    n, m = int(P[ly.JOINTS]), int(P[ly.AXES])
    r = np.empty(m)
    for i in range(m):
        r[i] = accel[i] - kin[ly.JDOT_DTHETA + i]
    J = ly.J_HAT  # J_hat[i, j] is kin[J + i * n + j]
    if n == 2 and m == 2:
        out[0], out[1] = solve2_kernel(kin[J], kin[J + 1], kin[J + 2], kin[J + 3], r[0], r[1])
        return
    if n == m:
        Jc = np.empty((m, m))
        for i in range(m):
            for j in range(n):
                Jc[i, j] = kin[J + i * n + j]
        solve_in_place(Jc, r)
        for j in range(n):
            out[j] = r[j]
        return
    kn = P[ly.NULL_GAIN]
    dn = 2.0 * np.sqrt(kn)
    for j in range(n):
        out[j] = kn * (P[ly.HOME + j] - theta[j]) - dn * dtheta[j]
    for i in range(m):
        r[i] -= jacobian_times(kin, n, i, out)
    lam2 = P[ly.DLS_DAMPING] ** 2
    A = np.empty((m, m))
    for i in range(m):
        for k in range(m):
            total = 0.0
            for j in range(n):
                total += kin[J + i * n + j] * kin[J + k * n + j]
            A[i, k] = total + (lam2 if i == k else 0.0)
    solve_in_place(A, r)
    for j in range(n):
        total = 0.0
        for i in range(m):
            total += kin[J + i * n + j] * r[i]
        out[j] += total

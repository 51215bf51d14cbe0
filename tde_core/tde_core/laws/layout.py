"""Where each number of a law lives in the flat arrays the compiled kernels take (MuJoCo's
mjModel/mjData idea): P holds a law's parameters, D its state, O what one step computed, and
KIN the estimated kinematics of the step (what `spaces.planar_kinematics` computes in closed form
for the 2-link arm, or a robot model fills for an n-joint arm).

Each array is laid out once, from a table of fields and their sizes, for the largest arm the
project describes: `MAX_JOINTS` joints and `MAX_AXES` error axes (the joint-space law has one axis
per joint; the task-space laws one per task coordinate, at most `MAX_TASK`). A law uses the first
n (joints) or m (axes) entries of each vector, with n and m stored in P (`JOINTS`, `AXES`); the
fuzzy vectors have one entry per fuzzy set (N_SETS = 5) and per axis.
"""

from __future__ import annotations

from collections.abc import Collection

import numpy as np

from ..variants import FUZZY as FUZZY_VARIANTS
from ..variants import SPACE

MAX_JOINTS = 7  # the Panda
MAX_TASK = 3  # end-effector position in space (2 for a planar arm)
MAX_AXES = MAX_JOINTS  # the joint-space law's axes are the joints
N_SETS = 5


class _Table:
    """Offsets of consecutive fields in one flat array."""

    def __init__(self) -> None:
        self.size = 0

    def field(self, size: int) -> int:
        at, self.size = self.size, self.size + size
        return at


# P: parameters (constant during a run)
_P = _Table()
PERIOD, P_EXP, Q_EXP = _P.field(1), _P.field(1), _P.field(1)  # L; p and q of eq 11
JOINTS, AXES = _P.field(1), _P.field(1)  # n joints; m axes of the error (n in joint space)
MBAR = _P.field(MAX_JOINTS)  # diag(Mbar), eq 14
GAIN_K = _P.field(MAX_AXES)  # diag(K), eq 11
K_SW, PHI = _P.field(MAX_AXES), _P.field(MAX_AXES)  # eqs 12/46/47
A, ETA_GAMMA, ETA_SIGMA = _P.field(MAX_AXES), _P.field(MAX_AXES), _P.field(MAX_AXES)  # rho = a + sigma; eq 34
SIGMA_MAX, GAMMA_MAX = _P.field(MAX_AXES), _P.field(MAX_AXES)  # projection bounds
CENTRES, WIDTHS = _P.field(N_SETS), _P.field(N_SETS)  # fuzzy sets of s, eq 25
TAU_INIT = _P.field(MAX_JOINTS)  # initial TDE torque
SIGMA0, GAMMA0 = _P.field(MAX_AXES), _P.field(N_SETS)  # initial sigma; gamma (the same for every axis)
HOME = _P.field(MAX_JOINTS)  # the posture the null-space term pulls toward (n > m)
NULL_GAIN, DLS_DAMPING = _P.field(1), _P.field(1)  # its gain [1/s^2]; lambda of the damped pseudo-inverse
TASK_SPACE, FUZZY, VELOCITY_DIFFERENCE, ELBOW_UP = _P.field(1), _P.field(1), _P.field(1), _P.field(1)  # 1.0 = yes
N_PARAMS = _P.size

# D: state (changes every step)
_D = _Table()
THETA_1, THETA_2, TAU_1 = _D.field(MAX_JOINTS), _D.field(MAX_JOINTS), _D.field(MAX_JOINTS)  # eq 14's history
T_1, T_2, T_PREV, STARTED = _D.field(1), _D.field(1), _D.field(1), _D.field(1)  # their times; 1.0 after a step
X_PREV, HAS_X_PREV = _D.field(MAX_TASK), _D.field(1)  # the previous measured x (task-space difference)
SIGMA, GAMMA = _D.field(MAX_AXES), _D.field(MAX_AXES * N_SETS)  # adaptive states (gamma: a row per axis)
X_TIME, DX_HELD = _D.field(1), _D.field(MAX_TASK)  # the time of the previous x; the dx of its change
N_STATE = _D.size

# O: one step's outputs (the law's internals, for logs and /tde/diagnostics)
_O = _Table()
TAU, E, DE, S, U_SW = (
    _O.field(MAX_JOINTS),
    _O.field(MAX_AXES),
    _O.field(MAX_AXES),
    _O.field(MAX_AXES),
    _O.field(MAX_AXES),
)
H_HAT = _O.field(MAX_JOINTS)
REF, DX = _O.field(MAX_AXES), _O.field(MAX_TASK)  # theta_d (joint space) or x_d (task space); dx (task space)
FUZZY_K, RHO, SIGMA_OUT = _O.field(MAX_AXES), _O.field(MAX_AXES), _O.field(MAX_AXES)
GAMMA_OUT = _O.field(MAX_AXES * N_SETS)
A_REF, ACCEL = _O.field(MAX_AXES), _O.field(MAX_AXES)  # ddx_d or ddtheta_d; the bracket of eq 15/22/46
TDE_ACCEL = _O.field(MAX_JOINTS)  # theta_ddot(t-L), eq 14
PSI = _O.field(MAX_AXES * N_SETS)  # psi(s), eq 26 (a row per axis)
JOINT_ACCEL = _O.field(MAX_JOINTS)  # the joint acceleration the torque is for (eqs 15/22/46 mapped)
N_OUT = _O.size

# KIN: the estimated kinematics at this step's measurement
_K = _Table()
J_HAT = _K.field(MAX_TASK * MAX_JOINTS)  # task space: J_hat (m x n, row-major, row stride n), eq 5
JDOT_DTHETA = _K.field(MAX_TASK)  # task space: J_hat_dot dtheta, eq 6
THETA_D, DTHETA_D, DDTHETA_D = _K.field(MAX_JOINTS), _K.field(MAX_JOINTS), _K.field(MAX_JOINTS)  # joint space
N_KIN = _K.size

# Status codes of a step
OK, TIME_NOT_INCREASING, OUT_OF_REACH, NON_FINITE = 0, 1, 2, 3

_JOINT_VECTORS = {"mbar": MBAR, "tau_init": TAU_INIT, "home": HOME}
_AXIS_VECTORS = {
    "K": GAIN_K,
    "k_sw": K_SW,
    "phi": PHI,
    "a": A,
    "eta_gamma": ETA_GAMMA,
    "eta_sigma": ETA_SIGMA,
    "sigma_max": SIGMA_MAX,
    "gamma_max": GAMMA_MAX,
    "sigma0": SIGMA0,
}
_SETS = {"fuzzy_centres": CENTRES, "fuzzy_widths": WIDTHS, "gamma0": GAMMA0}


def axes_of(variant: str, joints: int, task_axes: int) -> int:
    """m, the number of error axes: the joints in joint space, the task coordinates in task space."""
    return task_axes if SPACE[variant] == "task" else joints


def require_sizes(joints: int, task_axes: int) -> None:
    """ValueError unless an arm of `joints` joints and `task_axes` task coordinates fits the
    layout: 1 <= task axes <= joints, task axes <= MAX_TASK, joints <= MAX_JOINTS."""
    if not 1 <= task_axes <= min(joints, MAX_TASK) or joints > MAX_JOINTS:
        raise ValueError(
            f"an arm needs 1 <= task axes <= joints, task axes <= {MAX_TASK}, joints <= {MAX_JOINTS} "
            f"(laws.layout); got {joints} joints and {task_axes} task axes"
        )


def pack_params(variant: str, p: dict, joints: int = 2, task_axes: int = 2) -> np.ndarray:
    """P for validated parameters `p` (factory.validate_params) of `variant` on an arm of `joints`
    joints whose task has `task_axes` coordinates."""
    require_sizes(joints, task_axes)
    axes = axes_of(variant, joints, task_axes)
    P = np.zeros(N_PARAMS)
    P[PERIOD], P[P_EXP], P[Q_EXP] = p["period"], p["p"], p["q"]
    P[JOINTS], P[AXES] = joints, axes
    for table, size in ((_JOINT_VECTORS, joints), (_AXIS_VECTORS, axes), (_SETS, N_SETS)):
        for name, i in table.items():
            if name in p:
                P[i : i + size] = p[name]
    if variant != "afntsm":  # unused by sat variants; keeps the widths non-zero
        P[WIDTHS : WIDTHS + N_SETS] = 1.0
    P[NULL_GAIN] = p.get("null_gain", 0.0)
    P[DLS_DAMPING] = p.get("dls_damping", 0.0)
    P[TASK_SPACE] = float(SPACE[variant] == "task")
    P[FUZZY] = float(variant in FUZZY_VARIANTS)
    P[VELOCITY_DIFFERENCE] = float(p.get("velocity_source", "difference") == "difference")
    P[ELBOW_UP] = float(p.get("elbow", "up") == "up")
    return P


def sizes(P: np.ndarray) -> tuple[int, int]:
    """(n joints, m axes) of a law's P (of the first law of a batch)."""
    P = np.asarray(P, float).reshape(-1, N_PARAMS)
    return int(P[0, JOINTS]), int(P[0, AXES])


def initial_state(P: np.ndarray) -> np.ndarray:
    """D before the first update: no history, tau(-L) = tau_init, sigma0, gamma0 on every axis."""
    P = np.asarray(P, float)
    D = np.zeros(P.shape[:-1] + (N_STATE,))
    D[..., TAU_1 : TAU_1 + MAX_JOINTS] = P[..., TAU_INIT : TAU_INIT + MAX_JOINTS]
    D[..., SIGMA : SIGMA + MAX_AXES] = P[..., SIGMA0 : SIGMA0 + MAX_AXES]
    for i in range(MAX_AXES):
        D[..., GAMMA + i * N_SETS : GAMMA + (i + 1) * N_SETS] = P[..., GAMMA0 : GAMMA0 + N_SETS]
    return D


def internals_of(variant: str, O: np.ndarray, joints: int, axes: int) -> dict:
    """The named internals of one step (or of a log of steps: O of shape (..., N_OUT)) of a law
    with `joints` joints and `axes` error axes (layout.sizes)."""

    def vec(i, size=axes):
        return O[..., i : i + size].copy()

    out = {"e": vec(E), "de": vec(DE), "s": vec(S), "u_sw": vec(U_SW), "h_hat": vec(H_HAT, joints)}
    if variant == "joint_ntsm":
        out["theta_d"] = vec(REF)
    else:
        out["x_d"], out["dx"] = vec(REF), vec(DX)
    if variant == "afntsm":
        out.update(
            fuzzy_k=vec(FUZZY_K),
            rho=vec(RHO),
            sigma=vec(SIGMA_OUT),
            gamma=O[..., GAMMA_OUT : GAMMA_OUT + axes * N_SETS].reshape(O.shape[:-1] + (axes, N_SETS)),
        )
    return out


def flat_internals(
    variant: str, joints: int = 2, axes: int = 2, exclude: Collection[str] = ()
) -> tuple[tuple[str, ...], np.ndarray]:
    """The internals of one step as one flat vector (for a message of named values): the names,
    in internals_of's order with axis i of a vector as name_i, and where each value is in O, so
    that O[index] gives the values without building the dict of internals_of at every step.
    The defaults are the paper's 2-link arm."""
    where = internals_of(variant, np.arange(N_OUT, dtype=float), joints, axes)
    names, index = [], []
    for key, val in where.items():
        if key in exclude:
            continue
        flat = np.ravel(val).astype(np.intp)
        names += [key] if flat.size == 1 else [f"{key}_{i}" for i in range(flat.size)]
        index += flat.tolist()
    return tuple(names), np.array(index, np.intp)

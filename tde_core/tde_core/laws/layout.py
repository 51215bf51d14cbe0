"""Where each number of a law lives in the flat arrays the compiled kernels take (MuJoCo's
mjModel/mjData idea): P holds a law's parameters, D its state, O what one step computed.
Vectors have one entry per axis (n = 2); fuzzy vectors one per fuzzy set (M = 5)."""

from __future__ import annotations

from collections.abc import Collection

import numpy as np

from ..variants import FUZZY as FUZZY_VARIANTS
from ..variants import SPACE

N_AXES, N_SETS = 2, 5

# P: parameters (constant during a run)
PERIOD, P_EXP, Q_EXP = 0, 1, 2  # L; p and q of eq 11
MBAR, GAIN_K = 3, 5  # diag(Mbar), diag(K)
K_SW, PHI = 7, 9  # eqs 12/46/47
A, ETA_GAMMA, ETA_SIGMA = 11, 13, 15  # rho = a + sigma; eq 34
SIGMA_MAX, GAMMA_MAX = 17, 19  # projection bounds
CENTRES, WIDTHS = 21, 26  # fuzzy sets of s, eq 25
TAU_INIT, SIGMA0, GAMMA0 = 31, 33, 35  # initial TDE torque, sigma, gamma (gamma0 for both axes)
TASK_SPACE, FUZZY, VELOCITY_DIFFERENCE, ELBOW_UP = 40, 41, 42, 43  # 1.0 = yes
N_PARAMS = 44

# D: state (changes every step)
THETA_1, THETA_2, TAU_1 = 0, 2, 4  # theta(t-L), theta(t-2L), tau(t-L) of eq 14
T_1, T_2, T_PREV, STARTED = 6, 7, 8, 9  # their times; the previous update's time; 1.0 after it
X_PREV, HAS_X_PREV = 10, 12  # the previous measured x (task-space difference)
SIGMA, GAMMA = 13, 15  # adaptive states: sigma (n), gamma (n x M, row per axis)
X_TIME, DX_HELD = 25, 26  # the time of the previous x (its stamp); the dx of its change (a held pose)
N_STATE = 28

# O: one step's outputs (the law's internals, for logs and /tde/diagnostics)
TAU, E, DE, S, U_SW, H_HAT = 0, 2, 4, 6, 8, 10
REF, DX = 12, 14  # theta_d (joint space) or x_d (task space); dx (task space)
FUZZY_K, RHO, SIGMA_OUT, GAMMA_OUT = 16, 18, 20, 22
A_REF, ACCEL, TDE_ACCEL, PSI = (
    32,
    34,
    36,
    38,
)  # ddx_d or ddtheta_d; the bracket of eq 15/22/46; theta_ddot(t-L); psi(s) (n x M)
N_OUT = 48

# Status codes of a step
OK, TIME_NOT_INCREASING, OUT_OF_REACH, NON_FINITE = 0, 1, 2, 3

_VECTORS = {
    "mbar": MBAR,
    "K": GAIN_K,
    "k_sw": K_SW,
    "phi": PHI,
    "a": A,
    "eta_gamma": ETA_GAMMA,
    "eta_sigma": ETA_SIGMA,
    "sigma_max": SIGMA_MAX,
    "gamma_max": GAMMA_MAX,
    "tau_init": TAU_INIT,
    "sigma0": SIGMA0,
}
_SETS = {"fuzzy_centres": CENTRES, "fuzzy_widths": WIDTHS, "gamma0": GAMMA0}


def pack_params(variant: str, p: dict) -> np.ndarray:
    """P for validated parameters `p` (factory.validate_params) of `variant`."""
    P = np.zeros(N_PARAMS)
    P[PERIOD], P[P_EXP], P[Q_EXP] = p["period"], p["p"], p["q"]
    for name, i in _VECTORS.items():
        if name in p:
            P[i : i + N_AXES] = p[name]
    for name, i in _SETS.items():
        if name in p:
            P[i : i + N_SETS] = p[name]
    if variant != "afntsm":  # unused by sat variants; keeps the widths non-zero
        P[WIDTHS : WIDTHS + N_SETS] = 1.0
    P[TASK_SPACE] = float(SPACE[variant] == "task")
    P[FUZZY] = float(variant in FUZZY_VARIANTS)
    P[VELOCITY_DIFFERENCE] = float(p.get("velocity_source", "difference") == "difference")
    P[ELBOW_UP] = float(p.get("elbow", "up") == "up")
    return P


def initial_state(P: np.ndarray) -> np.ndarray:
    """D before the first update: no history, tau(-L) = tau_init, sigma0, gamma0 on every axis."""
    P = np.asarray(P, float)
    D = np.zeros(P.shape[:-1] + (N_STATE,))
    D[..., TAU_1 : TAU_1 + N_AXES] = P[..., TAU_INIT : TAU_INIT + N_AXES]
    D[..., SIGMA : SIGMA + N_AXES] = P[..., SIGMA0 : SIGMA0 + N_AXES]
    for i in range(N_AXES):
        D[..., GAMMA + i * N_SETS : GAMMA + (i + 1) * N_SETS] = P[..., GAMMA0 : GAMMA0 + N_SETS]
    return D


def internals_of(variant: str, O: np.ndarray) -> dict:
    """The named internals of one step (or of a log of steps: O of shape (..., N_OUT))."""

    def vec(i):
        return O[..., i : i + N_AXES].copy()

    out = {"e": vec(E), "de": vec(DE), "s": vec(S), "u_sw": vec(U_SW), "h_hat": vec(H_HAT)}
    if variant == "joint_ntsm":
        out["theta_d"] = vec(REF)
    else:
        out["x_d"], out["dx"] = vec(REF), vec(DX)
    if variant == "afntsm":
        out.update(
            fuzzy_k=vec(FUZZY_K),
            rho=vec(RHO),
            sigma=vec(SIGMA_OUT),
            gamma=O[..., GAMMA_OUT : GAMMA_OUT + N_AXES * N_SETS].reshape(O.shape[:-1] + (N_AXES, N_SETS)),
        )
    return out


def flat_internals(variant: str, exclude: Collection[str] = ()) -> tuple[tuple[str, ...], np.ndarray]:
    """The internals of one step as one flat vector (for a message of named values): the names,
    in internals_of's order with axis i of a vector as name_i, and where each value is in O, so
    that O[index] gives the values without building the dict of internals_of at every step."""
    where = internals_of(variant, np.arange(N_OUT, dtype=float))
    names, index = [], []
    for key, val in where.items():
        if key in exclude:
            continue
        flat = np.ravel(val).astype(np.intp)
        names += [key] if flat.size == 1 else [f"{key}_{i}" for i in range(flat.size)]
        index += flat.tolist()
    return tuple(names), np.array(index, np.intp)

"""Build a law by variant name with the paper's gains (section 4.1) as defaults.

Variants: the names the controller node takes as `variant` (tde_core.variants).

Choices where the paper is silent are parameters too (docs/paper.md, "Choices where the paper is silent").
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..kinematics import ELBOWS
from ..trajectory import LengthSignal, Trajectory, circle, reference_samples
from ..validation import require_choice, require_in_range, require_positive, require_vector
from ..variants import SPACE, VARIANTS
from .law import BatchLaw, TDELaw
from .layout import pack_params
from .ntsm import validate_pq
from .spaces import VELOCITY_SOURCES

# Every parameter of every law, with its default. Vectors have one entry per
# joint/task axis of the paper's arm (n = m = 2; validate_params broadcasts them to other arms); fuzzy
# vectors one entry per fuzzy set (M = 5).
DEFAULTS = {
    "period": 0.001,  # L = control period [s]
    "mbar": [0.15, 0.15],  # diag(Mbar)
    "K": [0.9, 0.9],  # diag(K), eq 11
    "p": 5,
    "q": 3,  # eq 11
    "k_sw": [10.0, 10.0],  # diag(K_sw), eqs 12/46 (sat variants)
    "phi": [0.04, 0.04],  # boundary layer Phi, eq 47 (sat variants)
    "a": [200.0, 200.0],  # rho = a + sigma (afntsm)
    "eta_gamma": [10.0, 10.0],  # eq 34
    "eta_sigma": [200.0, 200.0],  # eq 34
    "sigma0": [0.0, 0.0],  # initial sigma (not in the paper)
    "sigma_max": [100.0, 100.0],  # projection bound on sigma (not in the paper)
    "gamma_max": [50.0, 50.0],  # projection bound on |gamma| (not in the paper)
    "fuzzy_centres": [-0.04, -0.02, 0.0, 0.02, 0.04],  # NB NS ZE PS PB of s (not in the paper)
    "fuzzy_widths": [0.02, 0.02, 0.02, 0.02, 0.02],  # eq 25 widths (not in the paper)
    "gamma0": [-10.0, -5.0, 0.0, 5.0, 10.0],  # initial consequents (not in the paper)
    "l1_hat": 1.2,
    "l2_hat": 1.3,  # estimated link lengths (paper 4.1)
    "elbow": "up",  # IK branch for joint_ntsm
    "velocity_source": "difference",  # how dx is obtained (task-space laws)
    "tau_init": [0.0, 0.0],  # tau(-L) of the TDE history
}

# The largest valid value of each numeric parameter, element-wise (of |value| for the signed ones:
# fuzzy_centres, gamma0, tau_init). Far beyond any tuning of a 2-link arm at 1 kHz: a typo such as
# mbar:=[1e300, ...] is refused with its range, never turned into a torque.
UPPER = {
    "period": 0.1,
    "mbar": 1e3,
    "K": 1e3,
    "p": 99,
    "q": 99,
    "k_sw": 1e4,
    "phi": 10.0,
    "a": 1e5,
    "eta_gamma": 1e6,
    "eta_sigma": 1e6,
    "sigma0": 1e5,
    "sigma_max": 1e5,
    "gamma_max": 1e5,
    "fuzzy_centres": 10.0,
    "fuzzy_widths": 10.0,
    "gamma0": 1e5,
    "l1_hat": 100.0,
    "l2_hat": 100.0,
    "tau_init": 1e4,
}

# What each parameter is, for the controller node's parameter descriptions (`ros2 param describe`).
DESCRIPTIONS = {
    "period": "L, the control period [s]: the time delay of the TDE (eq 14)",
    "mbar": "diag(Mbar), the constant inertia gain of the TDE (eq 14), per joint",
    "K": "diag(K) of the sliding surface s = e + K de^(p/q) (eq 11), per axis",
    "p": "p of the fractional power p/q (eq 11): a positive odd integer, 1 < p/q < 2",
    "q": "q of the fractional power p/q (eq 11): a positive odd integer, 1 < p/q < 2",
    "k_sw": "diag(K_sw), the switching gain (eqs 12, 46), per axis",
    "phi": "Phi, the boundary layer of sat(s, Phi) (eq 47), per axis",
    "a": "a of rho = a + sigma, the fixed part of the adaptive gain (eq 22), per axis",
    "eta_gamma": "eta_gamma, the adaptation rate of the fuzzy consequents (eq 34), per axis",
    "eta_sigma": "eta_sigma, the adaptation rate of sigma (eq 34), per axis",
    "sigma0": "sigma at the start (not in the paper), per axis",
    "sigma_max": "the projection bound on sigma (not in the paper), per axis",
    "gamma_max": "the projection bound on |gamma| (not in the paper), per axis",
    "fuzzy_centres": "centres of the fuzzy sets NB NS ZE PS PB of s (eq 25; not in the paper), increasing",
    "fuzzy_widths": "widths of the fuzzy sets (eq 25; not in the paper)",
    "gamma0": "the fuzzy consequents at the start, one per set (not in the paper)",
    "l1_hat": "the estimated length of link 1 [m] (paper 4.1)",
    "l2_hat": "the estimated length of link 2 [m] (paper 4.1)",
    "elbow": "the inverse-kinematics branch of joint_ntsm: up or down",
    "velocity_source": "how the task-space laws get dx: difference (of the measured pose) or jacobian (J_hat dtheta)",
    "tau_init": "tau(-L), the TDE's torque before the first update [N m], per joint",
}
SIGNED = ("fuzzy_centres", "gamma0", "tau_init")  # their range is [-UPPER, UPPER]; the others' [0, UPPER]

# A redundant arm's task-space laws (more joints than task axes) also take these: the damped
# least-squares inverse of J_hat and the null-space posture term (spaces.task_space_to_joint).
REDUNDANT_DEFAULTS = {
    "null_gain": 25.0,  # k_n [1/s^2] of the null-space posture term (its damping is 2 sqrt(k_n))
    "dls_damping": 0.01,  # lambda of J+ = J^T (J J^T + lambda^2 I)^-1 [m/rad]
}
REDUNDANT_UPPER = {"null_gain": 1e4, "dls_damping": 1.0, "home": 2.0 * np.pi}
REDUNDANT_DESCRIPTIONS = {
    "null_gain": "k_n of the null-space posture term toward home (redundant arms) [1/s^2]",
    "dls_damping": "lambda of the damped least-squares inverse of J_hat (redundant arms) [m/rad]",
    "home": "the posture the null-space term pulls a redundant arm toward [rad], per joint",
}
JOINT_VECTORS = ("mbar", "tau_init", "home")  # one entry per joint
PLANAR_ONLY = {"l1_hat", "l2_hat", "elbow"}  # the 2-link arm's closed-form kinematics
KINEMATICS_OF_SPACE = {"task": "tde_core.arms.TaskKinematics", "joint": "tde_core.arms.JointReference"}
SET_VECTORS = ("fuzzy_centres", "fuzzy_widths", "gamma0")  # one entry per fuzzy set; the rest one per error axis


def parameter_range(name: str) -> tuple:
    """The valid range of a numeric law parameter, element-wise (p and q: odd integers in it)."""
    if name in ("p", "q"):
        return 1, UPPER[name]
    return (-UPPER[name] if name in SIGNED else 0.0), UPPER[name]


USED_BY = {
    "joint_ntsm": {"period", "mbar", "K", "p", "q", "k_sw", "phi", "l1_hat", "l2_hat", "elbow", "tau_init"},
    "task_ntsm": {"period", "mbar", "K", "p", "q", "k_sw", "phi", "l1_hat", "l2_hat", "velocity_source", "tau_init"},
    "afntsm": {
        "period",
        "mbar",
        "K",
        "p",
        "q",
        "a",
        "eta_gamma",
        "eta_sigma",
        "sigma0",
        "sigma_max",
        "gamma_max",
        "fuzzy_centres",
        "fuzzy_widths",
        "gamma0",
        "l1_hat",
        "l2_hat",
        "velocity_source",
        "tau_init",
    },
}


def default_params(variant: str) -> dict:
    """The defaults used by `variant` (a fresh copy)."""
    require_choice("variant", variant, VARIANTS)
    return {k: (list(v) if isinstance(v, list) else v) for k, v in DEFAULTS.items() if k in USED_BY[variant]}


def _redundant(variant: str, joints: int, task_axes: int) -> bool:
    return SPACE[variant] == "task" and joints > task_axes


def validate_params(variant: str, params: dict, joints: int = 2, task_axes: int = 2) -> dict:
    """Merge `params` over the defaults and check every value; ValueError says what and what is valid.

    `joints`, `task_axes`: the arm's n and m (the paper's arm: 2 and 2). Vectors have n entries
    (JOINT_VECTORS) or one per error axis; on an arm other than the paper's the 2-entry defaults
    are broadcast from their first entry, and `mbar` must be given (it is the arm's own). A
    redundant arm's task-space laws also take REDUNDANT_DEFAULTS and `home` (required)."""
    require_choice("variant", variant, VARIANTS)
    redundant = _redundant(variant, joints, task_axes)
    used = USED_BY[variant] | (set(REDUNDANT_DEFAULTS) | {"home"} if redundant else set())
    unknown = set(params) - used
    if unknown:
        raise ValueError(
            f"unknown parameter(s) for variant {variant}: {', '.join(sorted(unknown))}; "
            f"valid: {', '.join(sorted(used))}"
        )
    paper_arm = (joints, task_axes) == (2, 2)
    for name in ("mbar",) + (("home",) if redundant else ()):
        if not paper_arm and name not in params:
            raise ValueError(f"{name} must be given for an arm of {joints} joints ({joints} values, one per joint)")
    v = {**default_params(variant), **(REDUNDANT_DEFAULTS if redundant else {}), **params}
    U = {**UPPER, **REDUNDANT_UPPER}
    axes = task_axes if SPACE[variant] == "task" else joints

    def vector(name, size=None, positive=False):
        if size is None:
            size = joints if name in JOINT_VECTORS else axes
        value = v[name]
        if not paper_arm and name not in params and name in DEFAULTS and name not in SET_VECTORS and size != 2:
            value = DEFAULTS[name][0]  # the paper's default, on every axis
        low, high = (-U[name], U[name]) if name == "home" else parameter_range(name)
        return require_vector(name, value, size, positive=positive, low=low, high=high)

    out = {"period": require_positive("period", v["period"], U["period"])}
    out["p"], out["q"] = validate_pq(v["p"], v["q"])
    if max(out["p"], out["q"]) > U["p"]:
        raise ValueError(f"p and q must be <= {U['p']}, got p={out['p']}, q={out['q']}")
    out["mbar"] = vector("mbar", positive=True)
    out["K"] = vector("K", positive=True)
    out["l1_hat"] = require_positive("l1_hat", v["l1_hat"], U["l1_hat"])
    out["l2_hat"] = require_positive("l2_hat", v["l2_hat"], U["l2_hat"])
    out["tau_init"] = vector("tau_init")
    if "k_sw" in v:
        out["k_sw"] = vector("k_sw")
        out["phi"] = vector("phi", positive=True)
    if "elbow" in v:
        out["elbow"] = require_choice("elbow", v["elbow"], ELBOWS)
    if "velocity_source" in v:
        out["velocity_source"] = require_choice("velocity_source", v["velocity_source"], VELOCITY_SOURCES)
    if redundant:
        out["null_gain"] = require_in_range("null_gain", v["null_gain"], 0.0, U["null_gain"])
        out["dls_damping"] = require_in_range("dls_damping", v["dls_damping"], 0.0, U["dls_damping"])
        out["home"] = vector("home")
    if variant == "afntsm":
        out["a"] = vector("a", positive=True)
        for name in ("eta_gamma", "eta_sigma", "sigma0", "sigma_max", "gamma_max"):
            out[name] = vector(name)
        out["fuzzy_centres"] = vector("fuzzy_centres", 5)
        if not np.all(np.diff(out["fuzzy_centres"]) > 0):
            raise ValueError(
                f"fuzzy_centres must be strictly increasing (NB < NS < ZE < PS < PB), "
                f"got {out['fuzzy_centres'].tolist()}"
            )
        out["fuzzy_widths"] = vector("fuzzy_widths", 5, positive=True)
        out["gamma0"] = vector("gamma0", 5)
        # the projection keeps sigma in [0, sigma_max] and |gamma| <= gamma_max: a start outside
        # would be clamped silently after the first step
        if np.any(out["sigma0"] > out["sigma_max"]):
            raise ValueError(
                f"sigma0 must be <= sigma_max element-wise, got sigma0 = {out['sigma0'].tolist()}, "
                f"sigma_max = {out['sigma_max'].tolist()}"
            )
        if np.any(np.abs(out["gamma0"]).max() > out["gamma_max"]):
            raise ValueError(
                f"|gamma0| must be <= gamma_max on every axis, got gamma0 = {out['gamma0'].tolist()}, "
                f"gamma_max = {out['gamma_max'].tolist()}"
            )
    return out


def make_law(
    variant: str,
    trajectory: Trajectory | None = None,
    estimated_lengths: LengthSignal | None = None,
    kinematics: object | None = None,
    **params: object,
) -> TDELaw:
    """A ready law. `trajectory` defaults to the paper's circle (eq 45);
    `estimated_lengths` is a callable t -> lhat = (l1_hat, l2_hat), or t -> the (6,) row (l1_hat,
    l2_hat, and their first and second time derivatives), that overrides the constant estimate
    (case 1, "estimate" reading). joint_ntsm's reference derivatives include the rates (the
    estimate is the controller's own signal, so it knows them); a callable of lengths alone means
    rates 0.

    `kinematics`: the estimated kinematics of an n-joint arm (an object with `joints`,
    `task_size` and `fill`, e.g. tde_core.arms.TaskKinematics or JointReference) in place of the
    2-link arm's closed form; `trajectory` is then its task reference and `estimated_lengths`,
    `l1_hat`, `l2_hat` do not apply."""
    if kinematics is None:
        p = validate_params(variant, params)
        return TDELaw(
            variant, pack_params(variant, p), _trajectory(trajectory), _estimated_lengths(estimated_lengths, p)
        )
    if trajectory is None or estimated_lengths is not None:
        raise ValueError("an arm's kinematics need its own trajectory and take no estimated_lengths")
    space = getattr(kinematics, "space", None)
    if space != SPACE[variant]:
        raise ValueError(
            f"{variant} works in {SPACE[variant]} space and needs kinematics that fill it "
            f"({KINEMATICS_OF_SPACE[SPACE[variant]]}); got {type(kinematics).__name__}, for the {space} space"
        )
    joints, task = int(kinematics.joints), int(kinematics.task_size)
    planar = sorted(set(params) & PLANAR_ONLY)
    if planar:
        raise ValueError(
            f"{', '.join(planar)} apply to the paper's 2-link arm only: an arm whose kinematics come from its "
            f"model takes its estimate from the model (robot.RobotKinematics' length_scale)"
        )
    size = reference_samples(trajectory, [0.0]).shape[-1]
    if size != 3 * task:
        raise ValueError(
            f"the trajectory gives {size} numbers a sample, (x_d, dx_d, ddx_d) of {size // 3} axes; "
            f"the arm's task has {task} axes ({3 * task} numbers)"
        )
    p = validate_params(variant, params, joints, task)
    return TDELaw(variant, pack_params(variant, p, joints, task), trajectory, None, kinematics)


def make_batch_law(
    variant: str,
    params_list: Sequence[dict],
    trajectory: Trajectory | None = None,
    estimated_lengths: LengthSignal | None = None,
) -> BatchLaw:
    """B laws of one variant in one object: measurements of shape (B, 2) in, torques (B, 2) out.
    Each entry of `params_list` is validated like make_law's parameters; they may differ in
    everything but the period (simulate_batch also needs one l1_hat, l2_hat for the batch)."""
    if not params_list:
        raise ValueError("params_list must hold at least one parameter set")
    seen: dict = {}  # a sweep repeats parameter sets: validate each distinct one once
    checked = []
    for p in params_list:
        key = repr(sorted((k, np.asarray(v).tolist()) for k, v in dict(p).items()))  # exact float reprs
        if key not in seen:
            seen[key] = validate_params(variant, dict(p))
        checked.append(seen[key])
    periods = sorted({c["period"] for c in checked})
    if len(periods) > 1:
        raise ValueError(f"period must be the same for every law of a batch, got {periods}")
    P = np.stack([pack_params(variant, c) for c in checked])
    if estimated_lengths is None:
        fixed = np.array([[c["l1_hat"], c["l2_hat"], 0.0, 0.0, 0.0, 0.0] for c in checked])
        estimated_lengths = lambda t: fixed  # noqa: E731
    return BatchLaw(variant, P, _trajectory(trajectory), estimated_lengths)


def _trajectory(trajectory):
    return circle() if trajectory is None else trajectory


def _estimated_lengths(estimated_lengths, p):
    if estimated_lengths is None:
        fixed = np.array([p["l1_hat"], p["l2_hat"], 0.0, 0.0, 0.0, 0.0])
        estimated_lengths = lambda t: fixed  # noqa: E731
    return estimated_lengths

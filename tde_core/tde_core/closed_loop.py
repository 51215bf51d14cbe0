"""The in-process closed loop: plant + law, one control period per step.

At step k (t_k = k L): the plant's sensors are read, the law computes tau_k,
the plant integrates with tau_k held over [t_k, t_k+1]. The log holds steps
k = 0..N (N = duration / L); the command at k = N is computed but not applied.

Everything that does not depend on the loop (reference, link lengths, noise,
disturbance at the RK4 stage times) is sampled on the time grid first; then
one compiled kernel runs the loop with the same `planar_law_step` and `zoh_rk4` the
ROS nodes call step by step (`Plant`, `TDELaw`). A batch runs B such loops
(different seeds and gains) across the cores.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from . import jit
from .integrator import disturbance_samples, stage_times, zoh_rk4
from .jit import njit, prange
from .kinematics import forward_kinematics_kernel
from .laws import Measurement, TDELaw, make_batch_law, make_law
from .laws import layout as ly
from .laws.law import planar_law_step, raise_for
from .model import ArmModel, ArmParams
from .plant import Plant, PlantOutput
from .scenarios import Scenario
from .trajectory import Trajectory, length_rows, reference_samples


@dataclasses.dataclass
class Log:
    variant: str
    scenario: Scenario
    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    tau: np.ndarray
    x_true: np.ndarray
    x_measured: np.ndarray
    x_d: np.ndarray
    internals: dict[str, np.ndarray]

    @property
    def error_norm(self) -> np.ndarray:
        return np.linalg.norm(self.x_d - self.x_true, axis=-1)


def make_plant_and_law(
    variant: str,
    scenario: Scenario,
    law_params: dict | None = None,
    model: ArmModel = ArmModel(),
    trajectory: Trajectory | None = None,
    **plant_kwargs,
) -> tuple[Plant, TDELaw]:
    """The plant and the law of one run, for stepping them by hand (as the ROS graph does)."""
    law_params = dict(law_params or {})
    plant = Plant(model, scenario, trajectory, period=law_params.get("period", 1e-3), **plant_kwargs)
    law = make_law(
        variant,
        trajectory=plant.trajectory,
        estimated_lengths=scenario.estimated_lengths(),
        l1_hat=scenario.lhat[0],
        l2_hat=scenario.lhat[1],
        **law_params,
    )
    return plant, law


def measurement_of(out: PlantOutput) -> Measurement:
    """What the law sees of the plant's sensor readings."""
    return Measurement(out.theta, out.dtheta, out.x_measured)


@njit
def closed_loop_run(
    mp: ArmParams,
    P: np.ndarray,
    D: np.ndarray,
    theta0: np.ndarray,
    dtheta0: np.ndarray,
    period: float,
    substeps: int,
    t: np.ndarray,
    ref: np.ndarray,
    lhat: np.ndarray,
    plant_lengths: np.ndarray,
    noise: np.ndarray,
    dist: np.ndarray,
    theta: np.ndarray,
    dtheta: np.ndarray,
    tau: np.ndarray,
    x_true: np.ndarray,
    x_meas: np.ndarray,
    O: np.ndarray,
    codes: np.ndarray,
    steps: np.ndarray,
) -> None:
    """Run B loops (the rows of P and D) over the time grid t (N+1,) and fill the logs theta,
    dtheta, tau, x_true, x_meas (N+1, B, 2) and O (N+1, B, N_OUT), or O (1, B, N_OUT) to keep only
    the last step's internals; noise is (N+1, B, 2). codes[b], steps[b] become (layout.OK, N), or
    (error code, step) where loop b stopped (the law failed or tau was not finite). The plant steps
    all B arms together (integrator.zoh_rk4); B = 1 is one run."""
    n, B = t.shape[0] - 1, P.shape[0]
    q, v, u = np.empty((B, 2)), np.empty((B, 2)), np.zeros((B, 2))
    scratch = np.empty((3, B, 2))
    kin = np.zeros(ly.N_KIN)
    for b in range(B):
        q[b, 0], q[b, 1], v[b, 0], v[b, 1] = theta0[0], theta0[1], dtheta0[0], dtheta0[1]
        codes[b], steps[b] = ly.OK, n
    keep = O.shape[0] > n
    for k in range(n + 1):
        row = k if keep else 0
        for b in range(B):
            if codes[b] != ly.OK:
                continue
            theta[k, b, 0], theta[k, b, 1], dtheta[k, b, 0], dtheta[k, b, 1] = q[b, 0], q[b, 1], v[b, 0], v[b, 1]
            x1, x2 = forward_kinematics_kernel(plant_lengths[k, 0], plant_lengths[k, 1], q[b, 0], q[b, 1])
            x_true[k, b, 0], x_true[k, b, 1] = x1, x2
            x_meas[k, b, 0], x_meas[k, b, 1] = x1 + noise[k, b, 0], x2 + noise[k, b, 1]
            o = O[row, b]
            code = planar_law_step(
                P[b], D[b], t[k], theta[k, b], dtheta[k, b], x_meas[k, b], t[k], ref[k], lhat[k], kin, o
            )
            if code == ly.OK and not (np.isfinite(o[ly.TAU]) and np.isfinite(o[ly.TAU + 1])):
                code = ly.NON_FINITE
            if code != ly.OK:
                codes[b], steps[b] = code, k
                u[b, 0] = u[b, 1] = 0.0
                continue
            tau[k, b, 0], tau[k, b, 1] = o[ly.TAU], o[ly.TAU + 1]
            u[b, 0], u[b, 1] = o[ly.TAU], o[ly.TAU + 1]
        if k < n:
            zoh_rk4(mp, q, v, u, dist[k], period, substeps, scratch)


@njit(parallel=True)
def closed_loop_batch(
    mp: ArmParams,
    P: np.ndarray,
    D: np.ndarray,
    theta0: np.ndarray,
    dtheta0: np.ndarray,
    period: float,
    substeps: int,
    t: np.ndarray,
    ref: np.ndarray,
    lhat: np.ndarray,
    plant_lengths: np.ndarray,
    noise: np.ndarray,
    dist: np.ndarray,
    theta: np.ndarray,
    dtheta: np.ndarray,
    tau: np.ndarray,
    x_true: np.ndarray,
    x_meas: np.ndarray,
    O: np.ndarray,
    codes: np.ndarray,
    steps: np.ndarray,
    bounds: np.ndarray,
) -> None:
    """closed_loop_run on the slices bounds[c]:bounds[c+1] of the batch, one slice per thread."""
    for c in prange(bounds.shape[0] - 1):
        a, b = bounds[c], bounds[c + 1]
        closed_loop_run(
            mp,
            P[a:b],
            D[a:b],
            theta0,
            dtheta0,
            period,
            substeps,
            t,
            ref,
            lhat,
            plant_lengths,
            noise[:, a:b],
            dist,
            theta[:, a:b],
            dtheta[:, a:b],
            tau[:, a:b],
            x_true[:, a:b],
            x_meas[:, a:b],
            O[:, a:b],
            codes[a:b],
            steps[a:b],
        )


def _signals(plant: Plant, scenario: Scenario, law, n: int, noises) -> dict:
    """The run's exogenous signals on the grid t_k = k L, k = 0..n, exactly as Plant and TDELaw
    sample them step by step."""
    t = plant.time(np.arange(n + 1, dtype=np.int64))
    if scenario.estimated_lengths() is not None:
        lhat = np.broadcast_to(length_rows(law.estimated_lengths(t)), (n + 1, 6))
    else:  # constant estimates: one row per law, and one estimate for the whole batch
        rows = length_rows(law.estimated_lengths(0.0)).reshape(-1, 6)
        if np.any(rows != rows[0]):
            raise ValueError("l1_hat and l2_hat must be the same for every law of a batch")
        lhat = np.tile(rows[0], (n + 1, 1))
    stages = stage_times(t[:n, None], plant.period, plant.substeps)  # (n, 2 substeps + 1)
    return {
        "t": t,
        "ref": reference_samples(plant.trajectory, t),
        "lhat": np.ascontiguousarray(lhat),
        "plant_lengths": np.ascontiguousarray(plant.lengths(t)),
        "noise": np.stack(
            [np.zeros((n + 1, 2)) if nz is None else nz.sequence(t, plant.period) for nz in noises], axis=1
        ),  # (n + 1, B, 2)
        "dist": disturbance_samples(plant.scenario.disturbance(), stages),
    }


def simulate(
    variant: str,
    scenario: Scenario = Scenario(),
    duration: float = 20.0,
    law_params: dict | None = None,
    model: ArmModel = ArmModel(),
    trajectory: Trajectory | None = None,
    **plant_kwargs,
) -> Log:
    """One closed loop: a batch of one (simulate_batch), with its internals, without the batch axis."""
    log = simulate_batch(variant, [scenario], duration, [law_params], model, trajectory, internals=True, **plant_kwargs)
    arrays = {k: getattr(log, k)[:, 0] for k in ("theta", "dtheta", "tau", "x_true", "x_measured")}
    return Log(
        variant,
        scenario,
        log.t,
        **arrays,
        x_d=log.x_d[:, 0].copy(),
        internals={k: v[:, 0] for k, v in log.internals.items()},
    )


def simulate_batch(
    variant: str,
    scenarios: Sequence[Scenario],
    duration: float = 20.0,
    law_params: Sequence[dict | None] | None = None,
    model: ArmModel = ArmModel(),
    trajectory: Trajectory | None = None,
    internals: bool = False,
    **plant_kwargs,
) -> Log:
    """B closed loops at once (arrays with a batch axis after time: theta (N+1, B, 2), ...).

    `scenarios`: one per loop (same case and reading, any seeds); `law_params`: one dict per loop
    or None (gains, p/q and the rest may differ; the period and l1_hat, l2_hat may not). Gives the
    same numbers as B calls of `simulate` (tests/test_batch.py)."""
    scenarios = list(scenarios)
    if not scenarios:
        raise ValueError("a batch needs at least one scenario")
    base = dataclasses.replace(scenarios[0], seed=0)
    if any(dataclasses.replace(sc, seed=0) != base for sc in scenarios):
        raise ValueError("the scenarios of a batch may differ only in their seed")
    params = [dict(p or {}) for p in (law_params or [None] * len(scenarios))]
    if len(params) != len(scenarios):
        raise ValueError(f"law_params has {len(params)} entries for {len(scenarios)} scenarios")
    sc = scenarios[0]
    plant = Plant(model, sc, trajectory, period=params[0].get("period", 1e-3), **plant_kwargs)
    if plant.initial_theta.shape != (2,) or plant.initial_dtheta.shape != (2,):
        raise ValueError(
            f"a batch starts every loop from one state: initial_theta and initial_dtheta must have "
            f"shape (2,), got {plant.initial_theta.shape} and {plant.initial_dtheta.shape}"
        )
    law = make_batch_law(
        variant,
        [{"l1_hat": sc.lhat[0], "l2_hat": sc.lhat[1], **p} for p in params],
        trajectory=plant.trajectory,
        estimated_lengths=sc.estimated_lengths(),
    )
    if law.period != plant.period:
        raise ValueError(f"law period {law.period} s differs from the plant's {plant.period} s")
    n, b = int(round(duration / plant.period)), len(scenarios)
    sig = _signals(plant, sc, law, n, [s.noise() for s in scenarios])
    logs = {name: np.empty((n + 1, b, 2)) for name in ("theta", "dtheta", "tau", "x_true", "x_measured")}
    O = np.zeros((n + 1 if internals else 1, b, ly.N_OUT))
    codes, steps = np.zeros(b, np.int64), np.zeros(b, np.int64)
    threads = jit.numba.get_num_threads() if jit.COMPILED else 1
    bounds = np.linspace(0, b, min(threads, b) + 1).round().astype(np.int64)
    closed_loop_batch(
        model.params,
        law.P,
        law.D,
        plant.initial_theta,
        plant.initial_dtheta,
        plant.period,
        plant.substeps,
        sig["t"],
        sig["ref"],
        sig["lhat"],
        sig["plant_lengths"],
        sig["noise"],
        sig["dist"],
        logs["theta"],
        logs["dtheta"],
        logs["tau"],
        logs["x_true"],
        logs["x_measured"],
        O,
        codes,
        steps,
        bounds,
    )
    for i in range(b):
        _check(variant, int(codes[i]), int(steps[i]), sig)
    return Log(
        variant,
        sc,
        sig["t"],
        **logs,
        x_d=np.broadcast_to(sig["ref"][:, None, :2], (n + 1, b, 2)),  # one reference: a read-only view
        internals=ly.internals_of(variant, O, 2, 2) if internals else {},
    )


def _check(variant, code, k, sig) -> None:
    if code == ly.NON_FINITE:
        raise FloatingPointError(f"{variant}: non-finite torque at t = {sig['t'][k]:.3f} s")
    if code != ly.OK:
        raise_for(code, float(sig["t"][k]), float(sig["t"][k - 1]) if k else float("nan"), sig["lhat"][k])

"""The in-process closed loop: plant + law, one control period per step.

At step k (t_k = k L): the plant's sensors are read, the law computes tau_k,
the plant integrates with tau_k held over [t_k, t_k+1]. The log holds steps
k = 0..N (N = duration / L); the command at k = N is computed but not applied.
"""
from __future__ import annotations

import dataclasses
from typing import Dict, Optional

import numpy as np

from .laws import Measurement, make_batch_law, make_law
from .model import ArmModel
from .plant import BatchPlant, Plant
from .scenarios import Scenario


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
    internals: Dict[str, np.ndarray]

    @property
    def error_norm(self) -> np.ndarray:
        return np.linalg.norm(self.x_d - self.x_true, axis=-1)


def make_plant_and_law(variant: str, scenario: Scenario, law_params: Optional[dict] = None,
                       model: ArmModel = ArmModel(), trajectory=None, **plant_kwargs):
    law_params = dict(law_params or {})
    plant = Plant(model, scenario, trajectory, period=law_params.get("period", 1e-3), **plant_kwargs)
    law = make_law(variant, trajectory=plant.trajectory, lengths=scenario.estimated_lengths(),
                   l1_hat=scenario.l_hat[0], l2_hat=scenario.l_hat[1], **law_params)
    return plant, law


def measurement_of(out) -> Measurement:
    return Measurement(out.theta, out.dtheta, out.x_measured)


def simulate(variant: str, scenario: Scenario = Scenario(), duration: float = 20.0,
             law_params: Optional[dict] = None, model: ArmModel = ArmModel(), trajectory=None,
             **plant_kwargs) -> Log:
    plant, law = make_plant_and_law(variant, scenario, law_params, model, trajectory, **plant_kwargs)
    return _run(variant, scenario, plant, law, duration, internals=True)


def simulate_batch(variant: str, scenarios, duration: float = 20.0, law_params=None,
                   model: ArmModel = ArmModel(), trajectory=None, internals: bool = False, **plant_kwargs) -> Log:
    """B closed loops at once (arrays with a batch axis after time: theta (N+1, B, 2), ...).

    `scenarios`: one per loop (same case and reading, any seeds); `law_params`: one dict per loop
    or None. Gives the same numbers as B calls of `simulate` (tests/test_batch.py)."""
    scenarios = list(scenarios)
    params = [dict(p or {}) for p in (law_params or [None] * len(scenarios))]
    if len(params) != len(scenarios):
        raise ValueError(f"law_params has {len(params)} entries for {len(scenarios)} scenarios")
    period = params[0].get("period", 1e-3)
    plant = BatchPlant(model, scenarios, trajectory, period=period, **plant_kwargs)
    sc = scenarios[0]
    law = make_batch_law(variant, [{"l1_hat": sc.l_hat[0], "l2_hat": sc.l_hat[1], **p} for p in params],
                         trajectory=plant.trajectory, lengths=sc.estimated_lengths())
    return _run(variant, sc, plant, law, duration, internals)


def _run(variant, scenario, plant, law, duration, internals: bool) -> Log:
    n = int(round(duration / plant.period))
    shape = np.shape(plant.state.theta)
    rows = {name: np.empty((n + 1,) + shape) for name in ("theta", "dtheta", "tau", "x_true", "x_measured", "x_d")}
    t = np.empty(n + 1)
    logged: Dict[str, list] = {}
    for k in range(n + 1):
        out = plant.output()
        tau = law.update(out.t, measurement_of(out))
        t[k] = out.t
        rows["theta"][k], rows["dtheta"][k], rows["tau"][k] = out.theta, out.dtheta, tau
        rows["x_true"][k], rows["x_measured"][k] = out.x_true, out.x_measured
        rows["x_d"][k] = plant.trajectory.sample(out.t)[0]
        if internals:
            for key, val in law.internals.items():
                logged.setdefault(key, []).append(val)
        if not np.all(np.isfinite(tau)):
            raise FloatingPointError(f"{variant}: non-finite torque {tau} at t = {out.t:.3f} s")
        if k < n:
            plant.advance(tau)
    return Log(variant, scenario, t, **rows, internals={k: np.asarray(v) for k, v in logged.items()})

"""The in-process closed loop: plant + law, one control period per step.

At step k (t_k = k L): the plant's sensors are read, the law computes tau_k,
the plant integrates with tau_k held over [t_k, t_k+1]. The log holds steps
k = 0..N (N = duration / L); the command at k = N is computed but not applied.
"""
from __future__ import annotations

import dataclasses
from typing import Dict, Optional

import numpy as np

from .laws import Measurement, make_law
from .model import ArmModel
from .plant import Plant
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
    n = int(round(duration / plant.period))
    rows = {name: np.empty((n + 1, 2)) for name in ("theta", "dtheta", "tau", "x_true", "x_measured", "x_d")}
    t = np.empty(n + 1)
    internals: Dict[str, list] = {}
    for k in range(n + 1):
        out = plant.output()
        tau = law.update(out.t, measurement_of(out))
        t[k] = out.t
        rows["theta"][k], rows["dtheta"][k], rows["tau"][k] = out.theta, out.dtheta, tau
        rows["x_true"][k], rows["x_measured"][k] = out.x_true, out.x_measured
        rows["x_d"][k] = plant.trajectory.sample(out.t)[0]
        for key, val in law.internals.items():
            internals.setdefault(key, []).append(val)
        if not np.all(np.isfinite(tau)):
            raise FloatingPointError(f"{variant}: non-finite torque {tau} at t = {out.t:.3f} s")
        if k < n:
            plant.advance(tau)
    return Log(variant, scenario, t, **rows, internals={k: np.asarray(v) for k, v in internals.items()})

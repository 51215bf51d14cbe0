"""Run the paper's comparison in-process: several variants on one case, scored."""
from __future__ import annotations

from typing import Dict, Iterable, Optional

from .closed_loop import Log, simulate
from .metrics import DEFAULT_WINDOW, PAPER_RATIOS, tracking_metrics
from .scenarios import Scenario


def log_as_run(log: Log) -> dict:
    """The arrays the figures and the scorer use."""
    return {"t": log.t, "x_d": log.x_d, "x": log.x_true, "tau": log.tau,
            "switching": log.internals.get("u_sw")}


def run_comparison(scenario: Scenario, variants: Iterable[str], duration: float = 20.0,
                   window=DEFAULT_WINDOW, law_params: Optional[Dict[str, dict]] = None, progress=None):
    """{variant: Log}, {variant: metrics}."""
    logs, metrics = {}, {}
    for v in variants:
        if progress:
            progress(v)
        logs[v] = simulate(v, scenario, duration, law_params=(law_params or {}).get(v))
        metrics[v] = tracking_metrics(logs[v].t, logs[v].error_norm, window)
    return logs, metrics


def ratio_rows(metrics: Dict[str, dict], case: str):
    """(key, measured afntsm/joint, afntsm/task, paper's) rows where those variants ran."""
    rows = []
    if not {"afntsm", "joint_ntsm", "task_ntsm"} <= set(metrics):
        return rows
    for key in ("max", "rms"):
        a = metrics["afntsm"][key]
        paper = PAPER_RATIOS.get(case, {}).get(key)
        rows.append((key, a / metrics["joint_ntsm"][key], a / metrics["task_ntsm"][key], paper))
    return rows

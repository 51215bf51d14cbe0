"""Run the paper's comparison in-process: several variants on one case, scored."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

from .closed_loop import Log, simulate
from .metrics import DEFAULT_WINDOW, torque_metrics, tracking_metrics
from .scenarios import Scenario


def log_as_run(log: Log) -> dict:
    """The arrays the figures and the scorer use."""
    return {"t": log.t, "x_d": log.x_d, "x": log.x_true, "tau": log.tau, "switching": log.internals.get("u_sw")}


def _compare(variants, run, measure, progress, stopped) -> tuple[dict[str, Log], dict[str, dict]]:
    """run(v) -> Log and measure(log) -> metrics for each variant. `stopped`: a dict that takes
    {variant: why} of a variant that stops (ValueError) or diverges (FloatingPointError), the
    others running on; None: such a variant raises."""
    logs, metrics = {}, {}
    for v in variants:
        if progress:
            progress(v)
        try:
            logs[v] = run(v)
        except (ValueError, FloatingPointError) as exc:
            if stopped is None:
                raise
            stopped[v] = str(exc)
            continue
        metrics[v] = measure(logs[v])
    return logs, metrics


def run_comparison(
    scenario: Scenario,
    variants: Iterable[str],
    duration: float = 20.0,
    window: Sequence[float] = DEFAULT_WINDOW,
    law_params: dict[str, dict] | None = None,
    progress: Callable[[str], object] | None = None,
    stopped: dict[str, str] | None = None,
) -> tuple[dict[str, Log], dict[str, dict]]:
    """{variant: Log}, {variant: metrics}; `stopped` as in _compare."""
    return _compare(
        variants,
        lambda v: simulate(v, scenario, duration, law_params=(law_params or {}).get(v)),
        lambda log: tracking_metrics(log.t, log.error_norm, window),
        progress,
        stopped,
    )


def run_arm_comparison(
    robot: str,
    scenario: object,
    variants: Iterable[str],
    duration: float = 20.0,
    window: Sequence[float] = DEFAULT_WINDOW,
    progress: Callable[[str], object] | None = None,
    law_params: dict[str, dict] | None = None,
    stopped: dict[str, str] | None = None,
) -> tuple[dict[str, Log], dict[str, dict]]:
    """{variant: Log}, {variant: metrics} of an n-joint arm on MuJoCo (arms.simulate_arm); the
    metrics include the torques' (metrics.torque_metrics); `stopped` as in _compare."""
    from .arms import simulate_arm

    return _compare(
        variants,
        lambda v: simulate_arm(robot, v, scenario, duration, law_params=(law_params or {}).get(v)),
        lambda log: {**tracking_metrics(log.t, log.error_norm, window), **torque_metrics(log.t, log.tau, window)},
        progress,
        stopped,
    )

"""Tracking metrics as in the paper: MAX and RMS of ||x_d - x|| over the
second period of the circle, t in [10, 20] s, plus summary statistics."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

# The paper's ratios of afntsm to (joint_ntsm, task_ntsm), section 4.2.
PAPER_RATIOS = {
    "1": {"max": (0.032, 0.594), "rms": (0.011, 0.451)},
    "2": {"max": (0.031, 0.605), "rms": (0.011, 0.431)},
}

DEFAULT_WINDOW = (10.0, 20.0)


def default_window(t_end: float, period: float = 10.0) -> tuple[tuple[float, float], str]:
    """The second period [T, 2T] if the run covers it, else what there is."""
    if t_end >= 2 * period - 1e-9:
        return (period, 2 * period), "the second period"
    if t_end > period:
        return (period, t_end), f"[{period:g}, {t_end:g}] s: the run is shorter than two periods"
    return (0.0, t_end), f"[0, {t_end:g}] s: the run is shorter than one period"


def window_mask(t: ArrayLike, window: Sequence[float] = DEFAULT_WINDOW) -> np.ndarray:
    """Which of the times t lie in `window` [s] (its ends included, to rounding)."""
    t = np.asarray(t, float)
    eps = 1e-9
    return (t >= window[0] - eps) & (t <= window[1] + eps)


# The unit of each metric (metrics.json carries this table): errors in metres, times in seconds,
# torques in N m; the chattering index is the torque's total variation in the window, so N m,
# and per second of the window, N m/s.
UNITS = {
    "max": "m",
    "rms": "m",
    "mean": "m",
    "median": "m",
    "std": "m",
    "min": "m",
    "convergence_time": "s",
    "convergence_threshold": "m",
    "convergence_hold_s": "s",
    "window": "s",
    "max_abs_x": "m",
    "max_abs_y": "m",
    "rms_x": "m",
    "rms_y": "m",
    "tau_rms": "N m",
    "tau_peak": "N m",
    "chattering": "N m",
    "chattering_per_s": "N m/s",
}

DEFAULT_HOLD_S = 1.0


def convergence_time(
    t: ArrayLike, error_norm: ArrayLike, threshold: float = 1e-3, hold_s: float = DEFAULT_HOLD_S
) -> float | None:
    """The time after which the error norm stays below `threshold` [m] to the end of the run: the
    sample after the last one at or above it (a NaN counts as above). None when the error never
    stays below for `hold_s` seconds before the run ends: a run whose last few samples happen to
    dip below the threshold has not shown that it converged."""
    t = np.asarray(t, float)
    below = np.asarray(error_norm, float) < threshold  # False for NaN
    above = np.nonzero(~below)[0]
    if above.size == 0:
        start = 0
    elif above[-1] == below.size - 1:
        return None
    else:
        start = above[-1] + 1
    return float(t[start]) if t[-1] - t[start] >= hold_s - 1e-9 else None


def tracking_metrics(
    t: ArrayLike,
    error_norm: ArrayLike,
    window: Sequence[float] = DEFAULT_WINDOW,
    threshold: float = 1e-3,
    hold_s: float = DEFAULT_HOLD_S,
) -> dict:
    """MAX, RMS, mean, median, std, min of the error norm in `window`, and the convergence time
    (convergence_time: below `threshold` [m] from then to the end, for at least `hold_s`)."""
    t = np.asarray(t, float)
    err = np.asarray(error_norm, float)
    m = window_mask(t, window)
    if not np.any(m):
        raise ValueError(
            f"no samples in window [{window[0]}, {window[1]}] s (data spans "
            f"[{t[0] if t.size else 'nan'}, {t[-1] if t.size else 'nan'}] s)"
        )
    w = err[m]
    return {
        "max": float(np.max(w)),
        "rms": float(np.sqrt(np.mean(w * w))),
        "mean": float(np.mean(w)),
        "median": float(np.median(w)),
        "std": float(np.std(w)),
        "min": float(np.min(w)),
        "convergence_time": convergence_time(t, err, threshold, hold_s),
        "convergence_threshold": threshold,
        "convergence_hold_s": float(hold_s),
        "samples": int(w.size),
        "window": [float(window[0]), float(window[1])],
    }


def paper_ratio_rows(metrics: Mapping[str, Mapping], case: str | int) -> list[tuple]:
    """[(key, afntsm/joint_ntsm, afntsm/task_ntsm, the paper's pair or None)] for MAX and RMS when
    all three variants are in `metrics` ({variant: tracking metrics}); [] otherwise. The paper gives
    these ratios in its text (section 4.2, cases 1 and 2); its absolute values only in figures."""
    if not {"afntsm", "joint_ntsm", "task_ntsm"} <= set(metrics):
        return []
    rows = []
    for key in ("max", "rms"):
        a = metrics["afntsm"][key]
        rows.append(
            (
                key,
                a / metrics["joint_ntsm"][key],
                a / metrics["task_ntsm"][key],
                PAPER_RATIOS.get(str(case), {}).get(key),
            )
        )
    return rows


def axis_metrics(t: ArrayLike, x_d: ArrayLike, x: ArrayLike, window: Sequence[float] = DEFAULT_WINDOW) -> dict:
    """Per task axis: MAX |e| and RMS e in the window."""
    m = window_mask(t, window)
    e = (np.asarray(x_d, float) - np.asarray(x, float))[m]
    return {
        f"{key}_{axis}": float(fn(e[:, i]))
        for i, axis in enumerate("xyz"[: e.shape[1]])
        for key, fn in (("max_abs", lambda v: np.max(np.abs(v))), ("rms", lambda v: np.sqrt(np.mean(v * v))))
    }


def torque_metrics(t: ArrayLike, tau: ArrayLike, window: Sequence[float] = DEFAULT_WINDOW) -> dict:
    """Per joint: RMS and peak |tau| [N m], and the chattering index = total variation
    sum |tau_k+1 - tau_k| in the window [N m] (and per second of the window [N m/s])."""
    t = np.asarray(t, float)
    m = window_mask(t, window)
    tau = np.asarray(tau, float)[m]
    ok = np.all(np.isfinite(tau), axis=1)
    tau = tau[ok]
    span = float(t[m][-1] - t[m][0]) if np.count_nonzero(m) > 1 else 0.0
    out = {}
    for j in range(tau.shape[1]):
        tv = float(np.sum(np.abs(np.diff(tau[:, j])))) if len(tau) > 1 else 0.0
        out[f"tau_rms_{j + 1}"] = float(np.sqrt(np.mean(tau[:, j] ** 2))) if len(tau) else float("nan")
        out[f"tau_peak_{j + 1}"] = float(np.max(np.abs(tau[:, j]))) if len(tau) else float("nan")
        out[f"chattering_{j + 1}"] = tv
        out[f"chattering_per_s_{j + 1}"] = tv / span if span > 0 else float("nan")
    return out

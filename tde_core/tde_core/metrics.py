"""Tracking metrics as in the paper: MAX and RMS of ||x_d - x|| over the
second period of the circle, t in [10, 20] s, plus summary statistics."""
from __future__ import annotations

import numpy as np

# The paper's ratios of afntsm to (joint_ntsm, task_ntsm), section 4.2.
PAPER_RATIOS = {
    "1": {"max": (0.032, 0.594), "rms": (0.011, 0.451)},
    "2": {"max": (0.031, 0.605), "rms": (0.011, 0.431)},
}

DEFAULT_WINDOW = (10.0, 20.0)


def default_window(t_end: float, period: float = 10.0):
    """The second period [T, 2T] if the run covers it, else what there is."""
    if t_end >= 2 * period - 1e-9:
        return (period, 2 * period), "the second period"
    if t_end > period:
        return (period, t_end), f"[{period:g}, {t_end:g}] s: the run is shorter than two periods"
    return (0.0, t_end), f"[0, {t_end:g}] s: the run is shorter than one period"


def window_mask(t, window=DEFAULT_WINDOW) -> np.ndarray:
    t = np.asarray(t, float)
    eps = 1e-9
    return (t >= window[0] - eps) & (t <= window[1] + eps)


def tracking_metrics(t, error_norm, window=DEFAULT_WINDOW, threshold: float = 1e-3) -> dict:
    """MAX, RMS, mean, median, std, min of the error norm in `window`, and the
    convergence time: the first t after which the error stays below `threshold` [m]
    (None if it never does)."""
    t = np.asarray(t, float)
    err = np.asarray(error_norm, float)
    m = window_mask(t, window)
    if not np.any(m):
        raise ValueError(f"no samples in window [{window[0]}, {window[1]}] s (data spans "
                         f"[{t[0] if t.size else 'nan'}, {t[-1] if t.size else 'nan'}] s)")
    w = err[m]
    above = np.nonzero(err >= threshold)[0]
    if above.size == 0:
        conv = float(t[0])
    elif above[-1] == err.size - 1:
        conv = None
    else:
        conv = float(t[above[-1] + 1])
    return {
        "max": float(np.max(w)), "rms": float(np.sqrt(np.mean(w * w))), "mean": float(np.mean(w)),
        "median": float(np.median(w)), "std": float(np.std(w)), "min": float(np.min(w)),
        "convergence_time": conv, "convergence_threshold": threshold, "samples": int(w.size),
        "window": [float(window[0]), float(window[1])],
    }


def axis_metrics(t, x_d, x, window=DEFAULT_WINDOW) -> dict:
    """Per task axis: MAX |e| and RMS e in the window."""
    m = window_mask(t, window)
    e = (np.asarray(x_d, float) - np.asarray(x, float))[m]
    return {f"{key}_{axis}": float(fn(e[:, i])) for i, axis in enumerate("xy")
            for key, fn in (("max_abs", lambda v: np.max(np.abs(v))), ("rms", lambda v: np.sqrt(np.mean(v * v))))}


def torque_metrics(t, tau, window=DEFAULT_WINDOW) -> dict:
    """Per joint: RMS and peak |tau|, and the chattering index = total variation sum |tau_k+1 - tau_k|
    in the window (also per second)."""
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

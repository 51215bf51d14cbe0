"""Tracking metrics as in the paper: MAX and RMS of ||x_d - x|| over the
second period of the circle, t in [10, 20] s, plus summary statistics."""
from __future__ import annotations

import numpy as np

DEFAULT_WINDOW = (10.0, 20.0)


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

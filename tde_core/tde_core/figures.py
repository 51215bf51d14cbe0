"""The paper's figures (Figs 3-9 style) from run data, with matplotlib (Agg).

A run is a mapping with arrays `t` (N,), `x_d` (N, 2), `x` (N, 2), `tau`
(N, 2) and optionally `switching` (N, 2): the law's switching output
(k + rho s for afntsm, K_sw sat(s, Phi) otherwise). Used by tde-experiment
and tde-score alike.
"""
from __future__ import annotations

import os
from typing import Dict, Mapping

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_figures(runs: Mapping[str, Mapping[str, np.ndarray]], metrics: Mapping[str, Mapping[str, float]],
                  out_dir: str, title: str = "") -> Dict[str, str]:
    """Write the PNGs into out_dir; returns {figure name: path}."""
    plt = _pyplot()
    os.makedirs(out_dir, exist_ok=True)
    paths: Dict[str, str] = {}

    def save(fig, name):
        path = os.path.join(out_dir, f"{name}.png")
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths[name] = path

    first = next(iter(runs.values()))
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(first["x_d"][:, 0], first["x_d"][:, 1], "k--", lw=1.5, label="desired (eq 45)")
    for name, r in runs.items():
        ax.plot(r["x"][:, 0], r["x"][:, 1], lw=1, label=name)
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_aspect("equal"), ax.legend(), ax.grid(True)
    save(fig, "path")

    fig, ax = plt.subplots(figsize=(8, 4))
    for name, r in runs.items():
        ax.semilogy(r["t"], np.maximum(np.linalg.norm(r["x_d"] - r["x"], axis=1), 1e-9), lw=1, label=name)
    ax.set_xlabel("t [s]"), ax.set_ylabel("||x_d - x|| [m]"), ax.legend(), ax.grid(True, which="both")
    save(fig, "error_norm")

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, lab in enumerate("xy"):
        for name, r in runs.items():
            axes[i].plot(r["t"], r["x_d"][:, i] - r["x"][:, i], lw=1, label=name)
        axes[i].set_ylabel(f"e_{lab} [m]"), axes[i].grid(True)
    axes[0].legend(), axes[1].set_xlabel("t [s]")
    save(fig, "axis_errors")

    def per_joint(selected, key, ylabel, name):
        fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for i in range(2):
            for run_name, r in selected.items():
                axes[i].plot(r["t"], r[key][:, i], lw=0.8, label=run_name)
            axes[i].set_ylabel(ylabel.format(i + 1)), axes[i].grid(True)
        axes[0].legend(), axes[1].set_xlabel("t [s]")
        save(fig, name)

    per_joint(runs, "tau", "tau_{} [N m]", "torques")
    with_sw = {n: r for n, r in runs.items() if r.get("switching") is not None}
    if with_sw:
        per_joint(with_sw, "switching", "switching term {} [m/s^2]", "switching")

    names = list(metrics)
    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    for ax, key in zip(axes, ("max", "rms")):
        vals = [metrics[n][key] for n in names]
        ax.bar(names, vals, color=["C%d" % i for i in range(len(names))])
        ax.set_yscale("log"), ax.set_ylabel(f"{key.upper()} of ||x_d - x|| [m]"), ax.grid(True, axis="y")
        for i, v in enumerate(vals):
            ax.text(i, v, f"{v:.2e}", ha="center", va="bottom", fontsize=8)
    save(fig, "max_rms")
    return paths

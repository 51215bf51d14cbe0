"""The paper's figures (Figs 3-9 style) from run data, with matplotlib (Agg).

A run is a mapping with arrays `t` (N,), `x_d` (N, 2), `x` (N, 2), `tau` (N, 2), optionally
`switching` (N, 2): the law's switching output (k + rho s for afntsm, K_sw sat(s, Phi) otherwise),
and `variant`, which names the space of that term (tde_core.variants). Used by tde-experiment and
tde-score alike.

What each figure shows, and why:
- every figure is titled with the runs it shows and their case, reading and seed
  (`scenario_text`), so a PNG taken out of its report still says what it is; each run keeps its
  colour in every figure;
- time plots shade the scoring window, the span MAX and RMS are computed over;
- the error norm is on a log axis whose floor comes from the data after the first sample (the
  run starts on the reference, so its first errors are ~1e-12 m and would stretch the axis);
- the switching term gets one figure per space: m/s^2 for the task-space laws, rad/s^2 for
  joint_ntsm, never one axis for both;
- MAX and RMS are bars in mm on a linear axis; the paper gives its comparison as ratios of
  afntsm to the other two (its absolute values are in its figures only), so those ratios are
  drawn beside this run's;
- legends sit outside the axes, never on the data.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from .variants import AXES, SPACE, SWITCHING_UNIT


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _listed(values: Iterable, missing: str) -> str:
    """The distinct values in order of first appearance, comma-separated; `missing` if none."""
    seen = []
    for v in values:
        if v is not None and str(v) not in seen:
            seen.append(str(v))
    return ", ".join(seen) if seen else missing


def scenario_text(cases: Iterable, readings: Iterable, seeds: Iterable, extra: str = "") -> str:
    """'case 1 | reading b | seed 0': what the runs of a figure simulated. A seed is the
    simulator's; a run without one (a real arm) says so."""
    return " | ".join(
        p
        for p in (
            "case " + _listed(cases, "unknown"),
            "reading " + _listed(readings, "unknown"),
            "seed " + _listed(seeds, "none (no simulator)"),
            extra,
        )
        if p
    )


def _windows(metrics: Mapping[str, Mapping]) -> list:
    out = []
    for m in metrics.values():
        w = m.get("window")
        if w is not None and tuple(w) not in out:
            out.append(tuple(w))
    return out


def _shade(ax, windows, label=True):
    for i, (t0, t1) in enumerate(windows):
        ax.axvspan(t0, t1, color="0.85", zorder=0, lw=0, label="scoring window" if label and i == 0 else None)


def _log_floor(runs) -> float | None:
    """Half the 1st percentile of the positive error norms after each run's first sample."""
    values = []
    for r in runs.values():
        e = np.linalg.norm(np.asarray(r["x_d"], float) - np.asarray(r["x"], float), axis=1)[1:]
        values.append(e[np.isfinite(e) & (e > 0)])
    values = np.concatenate(values) if values else np.empty(0)
    return 0.5 * float(np.percentile(values, 1)) if values.size else None


def _legend(fig, axes):
    """One legend for the figure, outside the axes, below them."""
    handles, labels = [], []
    for ax in np.atleast_1d(axes):
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h), labels.append(lab)
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 4), fontsize=8)


def _columns(selected, key) -> int:
    """The most columns of `key` among the runs (2 for the paper's arm; joints or task axes of others)."""
    return max(np.asarray(r[key], float).shape[1] for r in selected.values())


def _axis_names(space, selected) -> list:
    """The switching term's axes beyond the paper's two: x, y, z in task space, joints 1..n in joint space."""
    n = _columns(selected, "switching")
    return [f"joint {j + 1}" for j in range(n)] if space == "joint" else list("xyz"[:n])


def _per_axis(plt, selected, key, ylabels, windows, colours, scale=1.0):
    """One panel per entry of `ylabels`; a run with fewer columns of `key` is left out of the rest."""
    rows = len(ylabels)
    fig, axes = plt.subplots(
        rows,
        1,
        figsize=(8, 3.25 * min(rows, 2) + 1.3 * max(rows - 2, 0)),
        sharex=True,
        layout="constrained",
        squeeze=False,
    )
    axes = axes[:, 0]
    for i in range(rows):
        _shade(axes[i], windows, label=i == 0)
        for name, r in selected.items():
            values = np.asarray(r[key], float)
            if i < values.shape[1]:
                axes[i].plot(r["t"], values[:, i] * scale, lw=0.8, label=name, color=colours[name])
        axes[i].set_ylabel(ylabels[i]), axes[i].grid(True)
    axes[-1].set_xlabel("t [s]")
    _legend(fig, axes)
    return fig


def _bar_labels(ax, bars, values, fmt):
    for b, v in zip(bars, values):
        ax.annotate(
            fmt.format(v),
            (b.get_x() + b.get_width() / 2, b.get_height()),
            ha="center",
            va="bottom",
            fontsize=8,
            xytext=(0, 2),
            textcoords="offset points",
        )


def _ratio_panel(ax, ratios):
    """afntsm's MAX and RMS as % of joint_ntsm's and task_ntsm's: this run's beside the paper's."""
    names, ours, paper = [], [], []
    for key, rj, rt, pair in ratios:
        for other, r, j in (("joint_ntsm", rj, 0), ("task_ntsm", rt, 1)):
            names.append(f"{key.upper()}\n/ {other}")
            ours.append(100 * r)
            paper.append(None if pair is None else 100 * pair[j])
    x = np.arange(len(names))
    bars = ax.bar(x - 0.2, ours, 0.4, color="C0", label="this run")
    _bar_labels(ax, bars, ours, "{:.1f}")
    shown = [(i, p) for i, p in enumerate(paper) if p is not None]
    if shown:
        pbars = ax.bar(
            [x[i] + 0.2 for i, _ in shown], [p for _, p in shown], 0.4, color="0.55", label="paper (section 4.2)"
        )
        _bar_labels(ax, pbars, [p for _, p in shown], "{:.1f}")
    ax.set_xticks(x, names, fontsize=8)
    ax.set_ylabel("afntsm as % of the other law [%]"), ax.grid(True, axis="y")


def path_plane(x_d: np.ndarray) -> tuple[int, int]:
    """The two axes a path is drawn in: x, y for the planar arms; for a path in space (n, 3) its
    two widest axes, in order (a circle in y-z: 1, 2)."""
    x_d = np.asarray(x_d, float)
    return tuple(sorted(np.argsort(np.ptp(x_d, axis=0))[-2:].tolist())) if x_d.shape[1] > 2 else (0, 1)


def make_figures(
    runs: Mapping[str, Mapping], metrics: Mapping[str, Mapping], about: str = "", ratios: Sequence = ()
) -> dict[str, object]:
    """{figure name: matplotlib Figure}, each titled with its runs' names and `about`
    (scenario_text). `metrics`: {run name: tracking metrics} (MAX, RMS and the window); `ratios`:
    metrics.paper_ratio_rows of the runs, drawn beside the MAX/RMS bars."""
    plt = _pyplot()
    figures: dict[str, object] = {}
    shown: dict[str, list] = {}  # figure name: the runs it shows
    windows = _windows(metrics)
    colours = {name: f"C{i % 10}" for i, name in enumerate(dict.fromkeys([*runs, *metrics]))}

    fig, ax = plt.subplots(figsize=(6, 6.5), layout="constrained")
    first = next(iter(runs.values()))
    x_d = np.asarray(first["x_d"], float)
    a, b = path_plane(x_d)
    ax.plot(x_d[:, a], x_d[:, b], "k--", lw=1.5, label="desired (eq 45)" if x_d.shape[1] == 2 else "desired")
    for name, r in runs.items():
        x = np.asarray(r["x"], float)
        if x.shape[1] == x_d.shape[1]:
            ax.plot(x[:, a], x[:, b], lw=1, label=name, color=colours[name])
    ax.set_xlabel(f"{'xyz'[a]} [m]"), ax.set_ylabel(f"{'xyz'[b]} [m]"), ax.grid(True)
    ax.set_aspect("equal", adjustable="datalim")
    _legend(fig, ax)
    figures["path"] = fig

    fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
    _shade(ax, windows)
    top = 0.0
    for name, r in runs.items():
        e = np.linalg.norm(np.asarray(r["x_d"], float) - np.asarray(r["x"], float), axis=1)
        ax.semilogy(r["t"], np.where(e > 0, e, np.nan), lw=1, label=name, color=colours[name])
        top = max(top, float(np.nanmax(e, initial=0.0)))
    floor = _log_floor(runs)
    if floor is not None and top > floor:
        ax.set_ylim(floor, 2 * top)
    ax.set_xlabel("t [s]"), ax.set_ylabel("||x_d - x|| [m]"), ax.grid(True, which="both")
    _legend(fig, ax)
    figures["error_norm"] = fig

    errors = {n: {"t": r["t"], "e": np.asarray(r["x_d"], float) - np.asarray(r["x"], float)} for n, r in runs.items()}
    labels = [f"e_{a} [mm]" for a in "xyz"[: _columns(errors, "e")]]
    figures["axis_errors"] = _per_axis(plt, errors, "e", labels, windows, colours, scale=1e3)
    labels = [f"tau_{j + 1} [N m]" for j in range(_columns(runs, "tau"))]
    figures["torques"] = _per_axis(plt, runs, "tau", labels, windows, colours)
    for space in ("task", "joint"):
        with_sw = {
            n: r
            for n, r in runs.items()
            if r.get("switching") is not None and SPACE.get(r.get("variant") or n) == space
        }
        if with_sw:
            unit = SWITCHING_UNIT[space]
            names = AXES[space] if _columns(with_sw, "switching") == 2 else _axis_names(space, with_sw)
            figures[f"switching_{space}"] = _per_axis(
                plt, with_sw, "switching", [f"switching term, {a} [{unit}]" for a in names], windows, colours
            )
            shown[f"switching_{space}"] = list(with_sw)

    names = list(metrics)
    panels = 3 if ratios else 2
    fig, axes = plt.subplots(1, panels, figsize=(4.2 * panels, 4.5), layout="constrained")
    for ax, key in zip(axes, ("max", "rms")):
        vals = [1e3 * metrics[n][key] for n in names]
        bars = ax.bar(names, vals, color=[colours[n] for n in names])
        _bar_labels(ax, bars, vals, "{:.3g}")
        ax.set_ylabel(f"{key.upper()} of ||x_d - x|| in the window [mm]"), ax.grid(True, axis="y")
        ax.tick_params(axis="x", labelsize=8)
    if ratios:
        _ratio_panel(axes[2], ratios)
        _legend(fig, axes[2])
    figures["max_rms"] = fig
    shown["max_rms"] = names

    for name, fig in figures.items():
        fig.suptitle(" | ".join(p for p in (_listed(shown.get(name, runs), "no run"), about) if p), fontsize=10)
    return figures


def write_figures(
    runs: Mapping[str, Mapping], metrics: Mapping[str, Mapping], out_dir: str, about: str = "", ratios: Sequence = ()
) -> dict[str, str]:
    """Write make_figures' PNGs into out_dir; returns {figure name: path}."""
    plt = _pyplot()
    os.makedirs(out_dir, exist_ok=True)
    paths: dict[str, str] = {}
    for name, fig in make_figures(runs, metrics, about, ratios).items():
        paths[name] = os.path.join(out_dir, f"{name}.png")
        fig.savefig(paths[name], dpi=110)
        plt.close(fig)
    return paths

"""Figures and reports a control engineer can use: titled, the window shaded, units per law,
MAX/RMS in mm beside the paper's ratios, legends off the data; a convergence time that means
the error stays below the threshold; a report folder that can move."""

import os
import shutil

import numpy as np
import pytest

from synthetic_bags import write_known_bag
from tde_analysis.score import main as score_main
from tde_core.figures import make_figures, scenario_text
from tde_core.metrics import PAPER_RATIOS, convergence_time, paper_ratio_rows, tracking_metrics

TIME_FIGURES = ("error_norm", "axis_errors", "torques", "switching_task", "switching_joint")


def _runs():
    """Three runs on the circle that start on the reference (first error ~0), with known errors."""
    t = np.arange(2001) * 0.01
    x_d = np.stack([1 + 0.6 * np.cos(np.pi * t / 5), 1 + 0.6 * np.sin(np.pi * t / 5)], axis=1)
    runs, metrics = {}, {}
    for i, variant in enumerate(("joint_ntsm", "task_ntsm", "afntsm")):
        amplitude = (0.1, 0.02, 0.01)[i]
        e = amplitude * np.stack([np.sin(t) ** 2, 0.5 * np.sin(2 * t)], axis=1) * (1 - np.exp(-t))[:, None]
        e[0] = 0.0
        e[1] = 1e-12
        runs[variant] = {
            "t": t,
            "x_d": x_d,
            "x": x_d - e,
            "tau": np.stack([np.sin(t), np.cos(t)], axis=1),
            "switching": np.stack([np.cos(t), (i + 1) * np.sin(t)], axis=1),
            "variant": variant,
        }
        metrics[variant] = tracking_metrics(t, np.linalg.norm(e, axis=1), (10.0, 20.0))
    return runs, metrics


@pytest.fixture(scope="module")
def figures():
    runs, metrics = _runs()
    about = scenario_text(["1"], ["b"], [7])
    figs = make_figures(runs, metrics, about, paper_ratio_rows(metrics, "1"))
    for fig in figs.values():
        fig.canvas.draw()
    yield figs, runs, metrics
    import matplotlib.pyplot as plt

    plt.close("all")


def test_convergence_means_below_the_threshold_from_then_to_the_end():
    t = np.arange(20001) * 1e-3
    err = np.full(t.size, 5e-3)
    err[-1] = 1e-4  # the last sample happens to dip below
    assert convergence_time(t, err, 1e-3) is None
    err[12000:] = 1e-4  # below from t = 12 s to the end
    assert convergence_time(t, err, 1e-3) == pytest.approx(12.0)
    err[15000:16000] = 2e-3  # back above for a second: converged only at 16 s
    assert convergence_time(t, err, 1e-3) == pytest.approx(16.0)
    err[19500:] = 1e-4  # below for the last 0.5 s only: not shown to stay
    err[16000:19500] = 2e-3
    assert convergence_time(t, err, 1e-3) is None
    assert convergence_time(t, err, 1e-3, hold_s=0.5) == pytest.approx(19.5)
    err[:] = 1e-4
    err[-3] = np.nan  # a NaN is not below
    assert convergence_time(t, err, 1e-3, hold_s=0.0) == pytest.approx(t[-2])
    assert tracking_metrics(t, np.full(t.size, 1e-4))["convergence_time"] == 0.0


def test_every_figure_is_titled_with_its_runs_case_reading_and_seed(figures):
    figs, runs, _ = figures
    assert set(figs) == {"path", "max_rms", *TIME_FIGURES}
    for name, fig in figs.items():
        title = fig.get_suptitle()
        assert "case 1" in title and "reading b" in title and "seed 7" in title, (name, title)
        shown = (
            ["joint_ntsm"]
            if name == "switching_joint"
            else (["task_ntsm", "afntsm"] if name == "switching_task" else list(runs))
        )
        assert title.startswith(", ".join(shown) + " | "), (name, title)
    assert scenario_text(["1"], ["plant"], [None]).endswith("seed none (no simulator)")


def test_time_figures_shade_the_scoring_window(figures):
    figs = figures[0]
    for name in TIME_FIGURES:
        for ax in figs[name].axes:
            spans = [
                p
                for p in ax.patches
                if p.get_label() in ("scoring window", "_nolegend_")
                or p.get_facecolor()[:3] == pytest.approx((0.85, 0.85, 0.85))
            ]
            assert any(p.get_x() == pytest.approx(10.0) and p.get_width() == pytest.approx(10.0) for p in spans), name


def test_legends_are_off_the_data(figures):
    for name, fig in figures[0].items():
        assert fig.legends, name
        assert not any(ax.get_legend() for ax in fig.axes), name
        for legend in fig.legends:
            box = legend.get_window_extent()
            for ax in fig.axes:
                assert not box.overlaps(ax.get_window_extent()), (name, ax.get_ylabel())


def test_error_axis_not_stretched_by_the_first_samples(figures):
    figs, runs, _ = figures
    low, high = figs["error_norm"].axes[0].get_ylim()
    later = np.concatenate([np.linalg.norm(r["x_d"] - r["x"], axis=1)[1:] for r in runs.values()])
    assert low > 1e-6 and high > np.max(later)  # the 1e-12 of the start is off the axis
    assert np.mean(later >= low) >= 0.99  # and 99 % of the rest is on it


def test_switching_term_in_each_laws_own_units(figures):
    figs = figures[0]
    joint, task = figs["switching_joint"], figs["switching_task"]
    assert all("[rad/s^2]" in ax.get_ylabel() for ax in joint.axes)
    assert all("[m/s^2]" in ax.get_ylabel() for ax in task.axes)
    assert [line.get_label() for line in joint.axes[0].lines] == ["joint_ntsm"]
    assert [line.get_label() for line in task.axes[0].lines] == ["task_ntsm", "afntsm"]


def test_max_rms_in_mm_on_a_linear_axis_beside_the_papers_ratios(figures):
    figs, _, metrics = figures
    axes = figs["max_rms"].axes
    for ax, key in zip(axes, ("max", "rms")):
        assert ax.get_yscale() == "linear" and "[mm]" in ax.get_ylabel()
        heights = [p.get_height() for p in ax.patches]
        assert heights == pytest.approx([1e3 * metrics[v][key] for v in metrics], rel=1e-12)
    ratio_heights = [p.get_height() for p in axes[2].patches]
    paper = [100 * r for key in ("max", "rms") for r in PAPER_RATIOS["1"][key]]
    assert ratio_heights[4:] == pytest.approx(paper)
    ours = [100 * metrics["afntsm"][k] / metrics[o][k] for k in ("max", "rms") for o in ("joint_ntsm", "task_ntsm")]
    assert ratio_heights[:4] == pytest.approx(ours)


def test_report_links_are_relative_and_survive_a_move(tmp_path, capsys):
    bags = tmp_path / "bags"
    for v in ("joint_ntsm", "task_ntsm", "afntsm"):
        write_known_bag(bags / v, variant=v, duration=12.0, with_switching=True, seed=42)
    rep = tmp_path / "out" / "report"
    assert score_main([str(bags / v) for v in ("joint_ntsm", "task_ntsm", "afntsm")] + ["--report", str(rep)]) == 0
    out = capsys.readouterr().out
    assert "chatter 1/2 [N m/s]" in out and "stays below 1 mm to the end, for at least 1 s" in out
    text = (rep / "report.md").read_text()
    assert str(tmp_path) not in text and "seed 42" in text
    shutil.move(str(tmp_path), str(tmp_path.parent / (tmp_path.name + "_moved")))
    moved = tmp_path.parent / (tmp_path.name + "_moved") / "out" / "report"
    links = [part.split(")")[0] for part in text.split("](")[1:]]
    assert len(links) == 3 + 7 + 1  # the bags, the figures and the animation
    for link in links:
        assert not os.path.isabs(link) and (moved / link).exists(), link
    import json

    doc = json.loads((moved / "metrics.json").read_text())
    assert doc["units"]["chattering_per_s"] == "N m/s" and doc["units"]["convergence_time"] == "s"

"""The in-process loop: determinism, metrics, and the paper's ordering (section 4.2)."""

import json

import numpy as np
import pytest

from tde_core.closed_loop import simulate
from tde_core.experiment import run_comparison
from tde_core.experiment_cli import main as experiment_main
from tde_core.metrics import tracking_metrics
from tde_core.scenarios import Scenario, disturbance_torque


def test_metrics_exact_on_known_errors():
    t = np.arange(0, 20001) * 1e-3
    err = np.where(t >= 10.0, 0.002 + 0.001 * np.sin(2 * np.pi * t), 0.5)
    m = tracking_metrics(t, err)
    w = err[10000:]
    assert m["max"] == pytest.approx(w.max(), abs=0) and m["min"] == pytest.approx(w.min(), abs=0)
    assert m["rms"] == pytest.approx(np.sqrt(np.mean(w**2)), rel=1e-15)
    assert m["samples"] == 10001
    assert m["convergence_time"] is None  # 0.003 m > 1 mm threshold at the end
    assert tracking_metrics(t, err, threshold=0.01)["convergence_time"] == pytest.approx(10.0)


def test_empty_window_is_a_clear_error():
    with pytest.raises(ValueError, match=r"no samples in window \[30.0, 40.0\] s"):
        tracking_metrics(np.arange(10) * 1e-3, np.zeros(10), (30.0, 40.0))


def test_same_seed_same_log_and_other_seed_other_noise():
    a = simulate("afntsm", Scenario("3", seed=4), 0.3)
    b = simulate("afntsm", Scenario("3", seed=4), 0.3)
    c = simulate("afntsm", Scenario("3", seed=5), 0.3)
    np.testing.assert_array_equal(a.tau, b.tau)
    np.testing.assert_array_equal(a.x_measured, b.x_measured)
    assert not np.array_equal(a.x_measured, c.x_measured)
    np.testing.assert_array_equal(a.x_true[0], c.x_true[0])


def test_case_3_noise_is_band_limited_white_noise_at_the_simulink_default_sample_time():
    """Power 4e-8 with the block's default sample time of 0.1 s (paper 4.2.3: "other parameters
    remain at default values"): each sample held for 0.1 s, sigma = sqrt(4e-8 / 0.1) = 0.63 mm."""
    noise = Scenario("3", seed=1).noise()
    t = np.arange(200_000) * 1e-3  # 200 s at the control rate: 2000 samples per axis
    held = np.array([noise.held(tk) for tk in t]).reshape(2000, 100, 2)
    assert np.all(held == held[:, :1])  # constant over each 0.1 s
    assert np.all(held[1:, 0] != held[:-1, 0])  # a new sample every 0.1 s
    assert held[:, 0].std() == pytest.approx(np.sqrt(4e-8 / 0.1), rel=0.05)
    assert abs(held[:, 0].mean()) < 0.1 * np.sqrt(4e-8 / 0.1)


def test_log_shapes_and_timing():
    log = simulate("task_ntsm", Scenario(), 0.05)
    assert log.t.shape == (51,) and log.tau.shape == (51, 2) and log.internals["s"].shape == (51, 2)
    np.testing.assert_allclose(np.diff(log.t), 1e-3)


def test_case2_disturbance_is_a_few_newton_metres_with_steps():
    d = np.array([disturbance_torque(t) for t in np.arange(0, 20, 1e-3)])
    assert 1.0 < np.abs(d).max() < 6.0
    assert disturbance_torque(3.0)[0] - disturbance_torque(3.0 - 1e-9)[0] == pytest.approx(2.0, abs=1e-6)


@pytest.mark.parametrize("case", ["1", "2"])
def test_paper_ordering_afntsm_beats_task_beats_joint(case):
    _, m = run_comparison(Scenario(case), ["joint_ntsm", "task_ntsm", "afntsm"], 20.0)
    for key in ("max", "rms"):
        assert m["afntsm"][key] < m["task_ntsm"][key] < m["joint_ntsm"][key], (key, m)


def test_experiment_cli_writes_json(tmp_path, capsys):
    out = tmp_path / "r.json"
    rc = experiment_main(
        [
            "--case",
            "2",
            "--duration",
            "10.5",
            "--window",
            "10",
            "10.5",
            "--json",
            str(out),
            "--plots",
            str(tmp_path / "fig"),
        ]
    )
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc["case"] == "2" and doc["reading"] == "plant" and doc["window"] == [10.0, 10.5]
    assert set(doc["results"]) == {"joint_ntsm", "task_ntsm", "afntsm"}
    assert all(doc["results"][v]["max"] >= doc["results"][v]["rms"] > 0 for v in doc["results"])
    assert "MAX" in capsys.readouterr().out
    assert (tmp_path / "fig" / "path.png").stat().st_size > 1000


def test_experiment_cli_rejects_unknown_variant(capsys):
    with pytest.raises(SystemExit) as e:
        experiment_main(["--variants", "afntsm,pid"])
    assert e.value.code == 2
    assert "valid: joint_ntsm, task_ntsm, afntsm" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args, message",
    [
        (["--duration", "0"], "--duration must be > 0 and <= 3600"),
        (["--duration", "-1"], "--duration must be > 0 and <= 3600"),
        (["--duration", "nan"], "--duration must be finite"),
        (["--duration", "inf"], "--duration must be finite"),
        (["--window", "0.4", "0.1"], "--window T0 T1 must have 0 <= T0 < T1 <= --duration (20.0 s)"),
        (["--duration", "5", "--window", "1", "6"], "--window T0 T1 must have 0 <= T0 < T1 <= --duration (5.0 s)"),
        (["--json", "/nonexistent-dir/r.json"], "--json /nonexistent-dir/r.json: no directory /nonexistent-dir"),
        (["--json", "."], "--json .: a directory"),
    ],
)
def test_experiment_cli_refuses_a_bad_run_before_running_it(capsys, args, message):
    """Found by review: --duration 0 ended in a ZeroDivisionError traceback after every variant
    had run, and an --json that could not be written failed with a traceback after the run, its
    work lost."""
    with pytest.raises(SystemExit) as e:
        experiment_main(["--variants", "afntsm", *args])
    err = capsys.readouterr().err
    assert e.value.code == 2 and message in err and "running" not in err, err


def test_experiment_cli_writes_the_figures_when_the_json_cannot_be_written(tmp_path, capsys, monkeypatch):
    import builtins

    real_open = builtins.open

    def full_disk(path, *a, **kw):
        if str(path).endswith("r.json"):
            raise OSError(28, "No space left on device", str(path))
        return real_open(path, *a, **kw)

    monkeypatch.setattr(builtins, "open", full_disk)
    out = ["--json", str(tmp_path / "r.json"), "--plots", str(tmp_path / "fig")]
    rc = experiment_main(["--variants", "afntsm", "--duration", "1.0", "--window", "0.5", "1.0", *out])
    err = capsys.readouterr().err
    assert rc == 1 and f"cannot write {tmp_path / 'r.json'}: No space left on device" in err, err
    assert (tmp_path / "fig" / "path.png").stat().st_size > 1000


def test_experiment_cli_keeps_the_results_of_the_variants_that_ran_when_one_diverges(tmp_path, capsys, monkeypatch):
    """A variant that diverges (as one does on the UR5e in case 3) is named, and the others'
    results are still printed and written (exit 1): before, the run printed the error alone."""
    import json

    from tde_core import experiment

    real = experiment.simulate

    def diverging(variant, *a, **kw):
        if variant == "task_ntsm":
            raise FloatingPointError("task_ntsm: non-finite torque at t = 0.400 s")
        return real(variant, *a, **kw)

    monkeypatch.setattr(experiment, "simulate", diverging)
    out = tmp_path / "r.json"
    rc = experiment_main(["--duration", "1.0", "--window", "0.5", "1.0", "--json", str(out)])
    captured = capsys.readouterr()
    assert rc == 1, captured.err
    lines = captured.out.splitlines()
    assert any(line.startswith("joint_ntsm ") for line in lines) and any(line.startswith("afntsm ") for line in lines)
    assert "task_ntsm    no result: task_ntsm: non-finite torque at t = 0.400 s" in lines, captured.out
    doc = json.loads(out.read_text())
    assert set(doc["results"]) == {"joint_ntsm", "afntsm"} and set(doc["no_result"]) == {"task_ntsm"}


@pytest.mark.parametrize("variant, case", [("afntsm", "1"), ("task_ntsm", "2"), ("afntsm", "3"), ("joint_ntsm", "1")])
def test_stepping_by_hand_gives_the_in_process_loop_bit_for_bit(variant, case):
    """What the ROS graph does in lock-step (Plant and TDELaw one step at a time, the measured
    torque fed back) gives exactly the whole-run loop's numbers: both go through the same compiled
    reference, kinematics, plant and law."""
    from tde_core.closed_loop import make_plant_and_law, measurement_of

    sc = Scenario(case, seed=3)
    log = simulate(variant, sc, 0.3)
    plant, law = make_plant_and_law(variant, sc)
    for k in range(log.t.size):
        out = plant.output()
        np.testing.assert_array_equal(out.x_true, log.x_true[k])
        np.testing.assert_array_equal(out.x_measured, log.x_measured[k])
        np.testing.assert_array_equal(out.theta, log.theta[k])
        tau = law.update(out.t, measurement_of(out))
        np.testing.assert_array_equal(tau, log.tau[k])
        np.testing.assert_array_equal(law.reference[:2], log.x_d[k])
        if k < log.t.size - 1:
            plant.advance(tau)


def test_case_1_lengths_follow_the_paper_whatever_the_controllers_estimate():
    """Paper 4.2.1: l1 = 1.2 + 0.1 sin(2 pi t), l2 = 1.3 + 0.1 sin(2 pi t), in both readings; a
    changed lhat (the controllers' estimate) does not move the real arm."""
    nominal = np.array([1.0, 1.2])
    for lhat in ((1.2, 1.3), (1.0, 1.2)):
        plant = Scenario("1", lhat=lhat).plant_lengths(np.array([0.0, 0.25]), nominal)
        np.testing.assert_allclose(plant, [[1.2, 1.3], [1.3, 1.4]], rtol=0, atol=1e-15)
        estimate = Scenario("1", reading="estimate", lhat=lhat).estimated_lengths()(0.25)
        w = 2 * np.pi  # rows with the rates: 0.1 w cos(w t), -0.1 w^2 sin(w t)
        np.testing.assert_allclose(estimate, [1.3, 1.4, 0.0, 0.0, -0.1 * w * w, -0.1 * w * w], rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match=r"length_centre\[1\] must be > 0"):
        Scenario("1", length_centre=(1.2, -1.0))
    with pytest.raises(ValueError, match="length_centre must be two link lengths"):
        Scenario("1", length_centre=(1.2,))


@pytest.mark.parametrize("case, reading", [("2", "plant"), ("3", "plant"), ("3", "estimate")])
def test_cumulative_cases_build_on_the_case_before(case, reading):
    """cumulative=True (paper 4.2.3, "based on the above simulation"): case 2 runs on case 1's
    kinematic uncertainty, case 3 on case 2's; without it each case stands alone."""
    t = np.array([0.0, 0.25, 3.5])
    nominal = np.array([1.0, 1.2])
    alone, built = Scenario(case, reading), Scenario(case, reading, cumulative=True)
    case1, case2 = Scenario("1", reading), Scenario("2", reading)
    np.testing.assert_array_equal(built.plant_lengths(t, nominal), case1.plant_lengths(t, nominal))
    assert (built.estimated_lengths() is None) == (reading == "plant")
    if reading == "estimate":
        np.testing.assert_array_equal(built.estimated_lengths()(t), case1.estimated_lengths()(t))
    assert built.disturbance() is case2.disturbance() is disturbance_torque
    assert (built.noise() is None) == (case == "2")
    np.testing.assert_array_equal(alone.plant_lengths(t, nominal), np.tile(nominal, (3, 1)))
    assert alone.estimated_lengths() is None and (alone.disturbance() is None) == (case == "3")
    with pytest.raises(ValueError, match="cumulative must be true or false, got 'yes'"):
        Scenario(case, cumulative="yes")


def test_experiment_cli_cumulative(tmp_path, capsys):
    """tde-experiment --case 3 --cumulative: case 3's noise on case 2 on case 1 (plant reading);
    the errors are case 1's centimetres, not case 3's millimetres alone."""
    out = tmp_path / "r.json"
    args = ["--case", "3", "--duration", "11", "--window", "10", "11", "--variants", "task_ntsm"]
    assert experiment_main(args + ["--cumulative", "--json", str(out)]) == 0
    assert "case 3 (reading plant, cumulative)" in capsys.readouterr().out
    built = json.loads(out.read_text())
    assert built["cumulative"] is True
    assert experiment_main(args + ["--json", str(out)]) == 0
    alone = json.loads(out.read_text())
    assert built["results"]["task_ntsm"]["max"] > 2 * alone["results"]["task_ntsm"]["max"]


def test_afntsm_advantage_over_task_ntsm_comes_from_the_a_s_term():
    """With the default fuzzy sets, k's slope at s = 0 is 248.9 against K_sw / Phi = 250 for
    task_ntsm's sat: k alone is no steeper. afntsm's lead is the a s term of rho s: with a ~ 0 and
    no adaptation it is level with task_ntsm; with a = 200 and no adaptation it keeps its lead."""
    from tde_core.laws import fuzzy_switching

    d = {"a": [1e-9, 1e-9], "eta_gamma": [0.0, 0.0], "eta_sigma": [0.0, 0.0]}
    centres, widths, gamma = [-0.04, -0.02, 0.0, 0.02, 0.04], [0.02] * 5, [-10.0, -5.0, 0.0, 5.0, 10.0]
    h = 1e-7
    slope = (
        fuzzy_switching(np.array(h), gamma, centres, widths) - fuzzy_switching(np.array(-h), gamma, centres, widths)
    ) / (2 * h)
    assert float(slope) == pytest.approx(248.9, abs=0.05) and float(slope) < 10.0 / 0.04
    sc = Scenario("2")

    def error(variant, params=None):
        log = simulate(variant, sc, 20.0, params)
        return tracking_metrics(log.t, log.error_norm)

    task, full = error("task_ntsm"), error("afntsm")
    no_a = error("afntsm", d)
    a_only = error("afntsm", {**d, "a": [200.0, 200.0]})
    for key in ("max", "rms"):
        assert full[key] / task[key] < 0.65, key
        assert 0.98 < no_a[key] / task[key] < 1.06, key
        assert a_only[key] / full[key] == pytest.approx(1.0, abs=0.01), key

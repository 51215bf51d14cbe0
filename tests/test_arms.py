"""The TDE laws on n-joint arms (tde_core.arms): Pinocchio's estimated kinematics, MuJoCo's physics."""

import json

import numpy as np
import pytest

from tde_core.arms import ArmScenario, arm_scenario, inverse_kinematics, simulate_arm
from tde_core.closed_loop import simulate
from tde_core.experiment_cli import main as experiment_main
from tde_core.metrics import tracking_metrics
from tde_core.robot import robot_kinematics
from tde_core.scenarios import Scenario
from tde_description import ROBOTS

WINDOW = (10.0, 20.0)


def _max(log):
    return tracking_metrics(log.t, log.error_norm, WINDOW)["max"]


@pytest.mark.parametrize("robot", ROBOTS)
def test_a_length_scale_set_later_equals_one_built_in(robot):
    n = robot_kinematics(robot).n
    rng = np.random.default_rng(3)
    later = robot_kinematics(robot, length_scale=1.0 + 0.1 * rng.normal(size=n))
    scale = 1.0 + 0.1 * rng.normal(size=n)
    built = robot_kinematics(robot, length_scale=scale)
    later.set_length_scale(scale)
    for q in rng.normal(size=(5, n)):
        np.testing.assert_allclose(later.position(q), built.position(q), atol=1e-15)
        np.testing.assert_allclose(later.jacobian(q), built.jacobian(q), atol=1e-15)


def test_inverse_kinematics_reaches_or_says_why():
    kin = robot_kinematics("panda")
    home = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    target = kin.position(home) + np.array([0.05, -0.03, 0.02])
    theta = inverse_kinematics(kin, target, home)
    np.testing.assert_allclose(kin.position(theta), target, atol=1e-12)
    with pytest.raises(ValueError, match="out of reach of the arm's kinematics"):
        inverse_kinematics(kin, [3.0, 0.0, 0.5], home)


def test_the_panda_in_the_kinematic_case_ranks_the_laws_as_the_paper_does(tmp_path):
    """tde-experiment --robot panda --case 1: afntsm <= task_ntsm < joint_ntsm (MAX), the paper's
    ranking on its own arm, here on a 7-joint arm simulated by MuJoCo."""
    out = tmp_path / "panda.json"
    assert experiment_main(["--robot", "panda", "--case", "1", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert (doc["robot"], doc["engine"], doc["case"]) == ("panda", "mujoco", "1")
    r = {v: doc["results"][v]["max"] for v in ("joint_ntsm", "task_ntsm", "afntsm")}
    print({v: f"{m * 1e3:.3f} mm" for v, m in r.items()})
    assert r["afntsm"] <= r["task_ntsm"] < r["joint_ntsm"]
    assert r["task_ntsm"] < 1e-3 < 0.02 < r["joint_ntsm"]  # sub-millimetre against the 8 % length error's centimetres


def test_the_cli_refuses_what_does_not_apply(capsys):
    with pytest.raises(SystemExit):
        experiment_main(["--robot", "ur5e", "--engine", "native"])
    assert "--engine native is the paper's 2-link model" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        experiment_main(["--robot", "panda", "--reading", "plant"])
    assert "--reading and --cumulative are the paper's readings" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        experiment_main(["--robot", "kuka"])
    assert "invalid choice: 'kuka'" in capsys.readouterr().err


@pytest.mark.parametrize("variant", ["joint_ntsm", "afntsm"])
def test_planar2_on_mujoco_tracks_like_the_native_model(variant):
    """The paper's nominal case on two physics codes: the closed-form model of eqs 42-44 and
    MuJoCo's rigid bodies from the URDF of Table 1. joint_ntsm's error is the kinematic estimate's
    (0.25 m) and agrees to 0.13 % (bound 0.5 %); the task-space laws' millimetre errors come from what TDE leaves
    of the dynamics, and MuJoCo's are 2-3x smaller: its Coulomb friction is a soft constraint
    (the native model's a regularised sgn) and eq 43's gravity is not Table 1's rigid bodies'
    (docs/paper.md). The margin stated in docs/arms.md is this test's."""
    native = _max(simulate(variant, Scenario("nominal"), 20.0))
    mujoco = _max(simulate_arm("planar2", variant, arm_scenario("planar2", "nominal"), 20.0))
    print(f"{variant}: native {native * 1e3:.3f} mm, MuJoCo {mujoco * 1e3:.3f} mm")
    if variant == "joint_ntsm":
        assert abs(mujoco - native) < 5e-3 * native
    else:
        assert 0.25 * native < mujoco < native


def test_the_null_space_term_keeps_a_redundant_arm_at_its_posture():
    """The Panda over one circle: with the posture term it comes back to its start posture, and
    without it the self-motion drifts (by about a radian on its most-moved joint)."""
    runs = {
        kn: simulate_arm("panda", "task_ntsm", ArmScenario("nominal"), 10.0, law_params={"null_gain": kn})
        for kn in (0.0, 25.0)
    }
    end = {kn: np.abs(log.theta[-1] - log.theta[0]).max() for kn, log in runs.items()}
    print({kn: f"{d:.3f} rad" for kn, d in end.items()})
    assert end[25.0] < 0.02 and end[0.0] > 0.5


def test_arm_scenarios_check_their_values():
    sc = ArmScenario("1", scale_offset=0.1, scale_amplitude=0.02)
    s = sc.length_scale(np.array([0.0, 0.25]), 3)
    np.testing.assert_allclose(s, [[1.1, 0.9, 1.1], [1.12, 0.92, 1.12]])
    np.testing.assert_allclose(ArmScenario("2").length_scale(0.25, 2), [1.08, 0.92])  # fixed outside case 1
    sc2 = ArmScenario("2", disturbance_fraction=0.1)
    tau = sc2.disturbance(np.linspace(0, 20, 20001), sc2.disturbance_peaks("panda", [100.0, 10.0, 50.0]))
    np.testing.assert_allclose(np.abs(tau).max(axis=0), [10.0, 1.0, 5.0], rtol=0.01)  # 10 % of each effort limit
    np.testing.assert_array_equal(sc2.disturbance_peaks("planar3", [1e3] * 3), [4.5, 2.8, 4.5])  # the paper's
    assert not ArmScenario("1").disturbance(np.ones(3), [1.0, 1.0]).any()
    for bad, match in (
        ({"case": "4"}, "case must be one of"),
        ({"scale_offset": 0.7}, "scale_offset must be in"),
        ({"scale_centre": (1.0, 3.0)}, "scale_centre must be in"),
        ({"disturbance_fraction": -0.1}, "disturbance_fraction must be in"),
    ):
        with pytest.raises(ValueError, match=match):
            ArmScenario(**bad)
    with pytest.raises(ValueError, match="scale_centre has 2 entries for an arm of 3 links"):
        ArmScenario(scale_centre=(1.0, 1.0)).length_scale(0.0, 3)


def test_the_posture_term_costs_planar3_tracking_even_in_the_exact_null_space():
    """The null-space term costs planar3 tracking (docs/arms.md), and not through the damped
    inverse: with lambda = 0, the posture's acceleration exactly in the null space of J_hat, the
    cost is the same (11 mm against 5.4 mm without the term)."""
    sc = arm_scenario("planar3", "nominal")

    def peak(params):
        return _max(simulate_arm("planar3", "task_ntsm", sc, 20.0, law_params=params))

    exact, without = peak({"null_gain": 25.0, "dls_damping": 0.0}), peak({"null_gain": 0.0})
    print(f"exact null space {exact * 1e3:.2f} mm, without the term {without * 1e3:.2f} mm")
    assert exact > 1.5 * without


@pytest.mark.parametrize(
    "robot, variant, case",
    [("panda", "afntsm", "1"), ("ur5e", "task_ntsm", "2"), ("panda", "afntsm", "3"), ("planar3", "joint_ntsm", "1")],
)
def test_stepping_plant_and_law_one_by_one_gives_simulate_arm_bit_for_bit(robot, variant, case):
    """What a lock-step graph does (the plant advanced with each torque the law gives for its
    sensors, TDELaw.update through the arm's kinematics) equals the in-process loop, bit for bit."""
    from tde_core.arms import ArmPlant, arm_law
    from tde_core.laws import Measurement

    scenario, duration = arm_scenario(robot, case, seed=4), 0.3
    log = simulate_arm(robot, variant, scenario, duration)
    plant = ArmPlant(robot, scenario)
    law = arm_law(plant, variant)
    taus, xs = [], []
    for k in range(len(log.t)):
        out = plant.output()
        tau = law.update(out.t, Measurement(out.theta, out.dtheta, out.x_measured))
        taus.append(tau)
        xs.append(out.x_true)
        if k < len(log.t) - 1:
            plant.advance(tau)
    np.testing.assert_array_equal(np.array(taus), log.tau)
    np.testing.assert_array_equal(np.array(xs), log.x_true)


def test_simulate_arm_stops_where_mujoco_resets_a_diverged_arm():
    """MuJoCo resets a state that blows up and carries on from there; the in-process loop stops
    at that step and says so (the warning counters, read by the compiled loop step)."""
    with pytest.raises(FloatingPointError, match=r"task_ntsm on ur5e: the arm diverged in the step from t = 0\.002 s"):
        simulate_arm("ur5e", "task_ntsm", arm_scenario("ur5e", "nominal"), 1.0, law_params={"mbar": [1000.0] * 6})


def test_simulate_arm_names_a_diverged_initial_state_as_such(monkeypatch):
    """A warning counter set before the first step (MuJoCo reset the initial state) is named as
    the initial state's, not as a step's."""
    from tde_core import arms
    from tde_core.mujoco_engine import DIVERGED_WARNINGS

    made = arms.ArmPlant

    def plant_whose_initial_state_diverged(*args, **kwargs):
        plant = made(*args, **kwargs)
        plant.arm.warnings[DIVERGED_WARNINGS[0]] = 1
        return plant

    monkeypatch.setattr(arms, "ArmPlant", plant_whose_initial_state_diverged)
    with pytest.raises(FloatingPointError, match=r"afntsm on ur5e: the arm diverged in its initial state"):
        simulate_arm("ur5e", "afntsm", arm_scenario("ur5e", "nominal"), 0.1)


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_length_scale_signal_gives_the_length_scales_bit_for_bit(robot):
    """ArmScenario.length_scale_signal (one time, what a controller takes each period) equals
    length_scale on the time grid (what simulate_arm takes), and is None where nothing varies."""
    n = robot_kinematics(robot).n
    scenario = arm_scenario(robot, "1")
    signal = scenario.length_scale_signal(n)
    t = np.arange(2001) * 1e-3
    grid = scenario.length_scale(t, n)
    assert np.ptp(grid, axis=0).min() > 0.0  # every link varies
    for k in range(0, t.size, 3):
        np.testing.assert_array_equal(signal(t[k]), grid[k])
        np.testing.assert_array_equal(signal(t[k]), scenario.length_scale(t[k], n))
    assert arm_scenario(robot, "2").length_scale_signal(n) is None

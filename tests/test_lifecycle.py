"""The managed controller (ROS 2 lifecycle): with autostart false it commands nothing until it is
configured and activated, whatever states flow; deactivated, it ramps the torque to zero and then
commands nothing; activated again, it resumes from the measured state within its effort-rate limit.
`tde-lifecycle` asks for the same transitions as `ros2 lifecycle set`."""

import json
import subprocess

import numpy as np

from ros_helpers import exe, program, start, stop, wait_for_text
from tde_core.controller import SAFETY_DEFAULTS

RATE_LIMIT = SAFETY_DEFAULTS["effort_rate_limit"]  # [N m/s]
PERIOD = 1e-3
RAMP_S = SAFETY_DEFAULTS["safe_ramp_s"]


def _between(times, values, t0, t1):
    return [v for t, v in zip(times, values) if t0 <= t < t1]


def _probe_run(env, tmp_path, sim_args, steps):
    sim = start(
        [exe("tde_sim_node", "simulator"), "--ros-args", "-p", "lockstep:=false", "-p", "brake:=true", *sim_args],
        env,
        tmp_path / "simulator.log",
    )
    ctl = start(
        [exe("tde_controller_node", "controller"), "--ros-args", "-p", "variant:=afntsm", "-p", "autostart:=false"],
        env,
        tmp_path / "controller.log",
    )
    try:
        assert wait_for_text(tmp_path / "controller.log", "unconfigured (autostart false)", timeout=60)
        # the steps begin once states reach the probe, so each window counts states from its start
        r = subprocess.run(
            program("lifecycle_probe", "/controller", "flowing", *steps),
            env=env,
            capture_output=True,
            text=True,
            timeout=180,
        )
        assert r.returncode == 0, r.stderr
        seen = json.loads(r.stdout.strip().splitlines()[-1])
        assert seen["steps"][0][0] == "flowing"
        seen["steps"] = seen["steps"][1:]
        return seen, (tmp_path / "controller.log").read_text()
    finally:
        for p in (ctl, sim):
            stop(p)


def _ramp(cmds, begin):
    """(first, last) indices of the ramp to zero in the command sequence, from index `begin` on.
    The commands of one writer arrive in order, but the probe's wall times lag behind them
    under load (a service reply can overtake queued commands), so the ramp is found by what it
    is: its first command repeats the torque being applied exactly (stop_command starts from
    it), and it ends at the first exact zero."""
    first = next(i for i in range(max(begin, 1), len(cmds)) if np.array_equal(cmds[i], cmds[i - 1]))
    last = next(i for i in range(first, len(cmds)) if not cmds[i].any())
    return first, last


def _check_ramp(ramp):
    """A linear ramp of one torque: every command is the first scaled by one factor, which falls
    to 0 over at most safe_ramp_s at the control rate."""
    assert len(ramp) - 1 <= RAMP_S / PERIOD + 5, len(ramp)
    tau0 = ramp[0]
    assert np.abs(tau0).max() > 1.0, "no torque to ramp from"
    j = int(np.argmax(np.abs(tau0)))
    factors = [float(r[j] / tau0[j]) for r in ramp]
    np.testing.assert_allclose(np.array(ramp), np.outer(factors, tau0), rtol=0, atol=1e-9)
    assert all(b <= a + 1e-12 for a, b in zip(factors, factors[1:])), "the ramp is not monotone"
    assert factors[0] == 1.0 and factors[-1] == 0.0, factors


def test_inactive_commands_nothing_then_activate_deactivate_activate(ros_env, tmp_path):
    steps = ["configure", "wait:2", "activate", "wait:3", "deactivate", "wait:1.5", "activate", "wait:3"]
    seen, log = _probe_run(ros_env(), tmp_path, ["-p", "duration_s:=30.0"], steps)
    assert [s[2] for s in seen["steps"] if not s[0].startswith("wait")] == [True] * 4, seen["steps"]
    t = {f"{name}{i}": when for i, (name, when, *_) in enumerate(seen["steps"])}
    t_inactive, t_active, t_deactivate, t_reactive = t["wait:21"], t["activate2"], t["deactivate4"], t["activate6"]
    cmd_t = [c[0] for c in seen["commands"]]
    cmds = [np.array(c[1:]) for c in seen["commands"]]
    # inactive: 2 s of states flowing, and not one command
    assert len(_between(seen["states"], seen["states"], t_inactive, t_active)) > 500
    assert not _between(cmd_t, cmds, 0.0, t_active), "an inactive controller commanded"
    # active: it commands (a command is received after it was published, so after the activation)
    begin = next(i for i, when in enumerate(cmd_t) if when >= t_deactivate)
    first, last = _ramp(cmds, begin)
    assert first > 500, first
    # deactivated: the torque being applied ramps to zero within safe_ramp_s, then nothing: the
    # next command comes after the second activation
    _check_ramp(cmds[first : last + 1])
    assert last + 1 < len(cmds) and cmd_t[last + 1] >= t_reactive, "commands after the ramp"
    # active again: commands resume, each within the rate limit of the one before (no spike)
    resumed = cmds[last + 1 :]
    assert len(resumed) > 500
    steps = np.abs(np.diff(np.array([np.zeros(2), *resumed]), axis=0))
    assert steps.max() <= RATE_LIMIT * PERIOD * (1 + 1e-9), steps.max()
    assert [s for s in seen["stamped"] if s[0] > 0], "no stamped command"
    assert "protective stop" not in log, log[-2000:]


def test_tde_lifecycle_gets_and_sets_states(ros_env, tmp_path):
    env = ros_env()
    ctl = start(
        [exe("tde_controller_node", "controller"), "--ros-args", "-p", "variant:=task_ntsm", "-p", "autostart:=false"],
        env,
        tmp_path / "controller.log",
    )
    tool = exe("tde_bringup", "tde-lifecycle")

    def run(*args):
        r = subprocess.run([tool, *args], env=env, capture_output=True, text=True, timeout=60)
        return r.returncode, r.stdout.strip(), r.stderr.strip()

    try:
        assert wait_for_text(tmp_path / "controller.log", "unconfigured (autostart false)", timeout=60)
        assert run("/controller", "get") == (0, "unconfigured [1]", "")
        assert run("/controller", "activate")[0] == 1  # not from unconfigured: refused
        assert run("/controller", "configure") == (0, "inactive [2]", "")
        assert run("/controller", "activate") == (0, "active [3]", "")
        assert run("/controller", "deactivate") == (0, "inactive [2]", "")
        assert run("/controller", "cleanup") == (0, "unconfigured [1]", "")
        assert run("/controller", "configure") == (0, "inactive [2]", "")  # configured again, after cleanup
        code, _, err = run("/nobody", "get", "--timeout", "1")
        assert code == 2 and "no service /nobody/get_state" in err, err
        assert run("/controller", "shutdown") == (0, "finalized [4]", "")
    finally:
        stop(ctl)


def test_a_lockstep_run_pauses_while_the_controller_is_inactive(ros_env, tmp_path):
    """Lock-step: the simulator waits for each state's command, so a deactivated controller pauses
    the run; activated again, it answers the state that waited, and the run ends complete. 8 s:
    the pause comes after progress 1000 and the probe's start-up (about 2 s), before the end."""
    env = ros_env()
    ctl = start(
        [exe("tde_controller_node", "controller"), "--ros-args", "-p", "variant:=afntsm", "-p", "state_timeout_s:=0.0"],
        env,
        tmp_path / "controller.log",
    )
    sim = start(
        [exe("tde_sim_node", "simulator"), "--ros-args", "-p", "duration_s:=8.0"],
        env,
        tmp_path / "simulator.log",
    )
    try:
        assert wait_for_text(tmp_path / "simulator.log", "progress 1000/", timeout=60)
        r = subprocess.run(
            program("lifecycle_probe", "/controller", "deactivate", "wait:1.5", "activate", "wait:0.5"),
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert r.returncode == 0, r.stderr
        seen = json.loads(r.stdout.strip().splitlines()[-1])
        assert sim.wait(120) == 0, (tmp_path / "simulator.log").read_text()[-2000:]
    finally:
        for p in (ctl, sim):
            stop(p)
    assert [s[2] for s in seen["steps"]] == [True, True, True, True], seen["steps"]
    final = (tmp_path / "simulator.log").read_text()
    # the simulator's progress lines (one per 1000 steps, a fraction of a second apart in
    # lock-step) stop for as long as the controller is inactive
    times = [float(line.split("] [")[1]) for line in final.splitlines() if "]: progress " in line]
    assert max(np.diff(times)) > 1.2, np.diff(times)
    assert "finished: 8001 states published" in final and "'commands': 8001" in final, final[-1500:]


def test_rejected_states_get_no_command_while_inactive_and_a_latched_fault_blocks_cleanup(ros_env, tmp_path):
    """Every state names other joints, so each is rejected: inactive, the controller answers none
    (it answered each with a safe command before); active, the rejections make a protective stop,
    which cleanup does not clear (it needs ~/reset)."""
    seen, log = _probe_run(
        ros_env(),
        tmp_path,
        ["-p", "duration_s:=30.0", "-p", "joints:=[a, b]"],
        ["configure", "wait:2", "activate", "wait:1.5", "deactivate", "cleanup", "wait:0.3"],
    )
    t_active = seen["steps"][2][1]
    assert len([w for w in seen["states"] if w < t_active]) > 500, "states flowed while inactive"
    assert not [c for c in seen["commands"] if c[0] < t_active], "an inactive controller commanded"
    assert "protective stop" in log, log[-2000:]
    assert [s[0] for s in seen["steps"] if not s[2]] == ["cleanup"], seen["steps"]
    assert "not cleaned up: protective stop" in log and "latched" in log, log[-2000:]


def test_a_cleanup_right_after_deactivate_lets_the_ramp_end_at_zero(ros_env, tmp_path):
    seen, log = _probe_run(
        ros_env(),
        tmp_path,
        ["-p", "duration_s:=30.0"],
        ["configure", "wait:1", "activate", "wait:1.5", "deactivate", "cleanup", "wait:0.5"],
    )
    assert all(s[2] for s in seen["steps"]), seen["steps"]
    t_deactivate = seen["steps"][4][1]
    cmd_t = [c[0] for c in seen["commands"]]
    cmds = [np.array(c[1:]) for c in seen["commands"]]
    first, last = _ramp(cmds, next(i for i, when in enumerate(cmd_t) if when >= t_deactivate))
    _check_ramp(cmds[first : last + 1])  # the cleanup ran the ramp under way to its end
    assert last == len(cmds) - 1, "commands after the ramp's zero"

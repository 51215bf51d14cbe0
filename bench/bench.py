"""bench/bench.py: measure speed against the project's targets and print every figure beside its target.

    python bench/bench.py [inprocess|graph|lockstep|score ...] [--json FILE] [--markdown FILE]

`make bench` runs it and writes bench/results.json and bench/results.md; docs/performance.md
shows the table of the last run that was committed.

Every number is measured on this machine when it runs; a missed target comes with a profile of
where the time goes. Benchmarks print; they never fail a test.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

PARTS = ("inprocess", "arms", "lockstep", "graph", "viz", "score", "soak")


def _row(name, target, measured, unit, ok, note=""):
    return {"figure": name, "target": target, "measured": measured, "unit": unit, "met": bool(ok), "note": note}


def _profile(fn, top=8) -> str:
    pr = cProfile.Profile()
    pr.enable()
    fn()
    pr.disable()
    out = io.StringIO()
    pstats.Stats(pr, stream=out).sort_stats("tottime").print_stats(top)
    lines = [ln for ln in out.getvalue().splitlines() if ln.strip()]
    start = next((i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls")), 0)
    return "\n".join(lines[start : start + top + 1])


def _timed(fn, repeats: int) -> list:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _spread(walls) -> str:
    return f"median of {len(walls)}; min {min(walls):.3g}, max {max(walls):.3g} s"


def bench_inprocess(quick=False) -> dict:
    """Compiled kernels: the first call in a process loads them from numba's on-disk cache (or
    compiles them, once per checkout) and is timed apart; the figures are medians over repeats."""
    from tde_core import jit
    from tde_core.closed_loop import simulate, simulate_batch
    from tde_core.laws import VARIANTS
    from tde_core.scenarios import Scenario

    rows, profiles = [], {}
    t0 = time.perf_counter()
    for v in VARIANTS:
        simulate(v, Scenario("3"), 0.01)
    load = time.perf_counter() - t0
    rows.append(
        _row(
            "first runs in a process (kernel load)",
            "-",
            round(load, 2),
            "s",
            True,
            "numba "
            + ("compiled" if jit.COMPILED else "MISSING: plain Python")
            + "; loads cached machine code, or compiles it on a fresh checkout",
        )
    )
    duration = 20.0
    for v in VARIANTS:
        walls = _timed(lambda v=v: simulate(v, Scenario("1"), duration), 5)
        wall = float(np.median(walls))
        rows.append(
            _row(
                f"one 20 s run, {v}",
                "<= 0.2 s (100x real time)",
                round(wall, 3),
                "s",
                wall <= 0.2,
                f"{duration / wall:.0f}x real time; {_spread(walls)}",
            )
        )
    n, sim_s = (256, 0.2) if quick else (1024, 1.0)
    scen = [Scenario("3", seed=i) for i in range(n)]
    for v in VARIANTS:
        simulate_batch(v, scen, 0.05)  # warm: same shapes, memory in the allocator
        walls = _timed(lambda v=v: simulate_batch(v, scen, sim_s), 3)
        wall = float(np.median(walls))
        steps = n * (int(round(sim_s * 1000)) + 1)
        rate = steps / wall
        rows.append(
            _row(
                f"batched N={n}, {v}",
                ">= 1e6 steps/s",
                round(rate),
                "steps/s",
                rate >= 1e6,
                f"{steps} steps (case 3, seeds 0..{n - 1}); {_spread(walls)}",
            )
        )
    if not all(r["met"] for r in rows):
        profiles["in-process kernels"] = kernel_profile()
    return {"rows": rows, "profiles": profiles}


def bench_arms() -> dict:
    """The Panda on MuJoCo in-process (tde_core.arms.simulate_arm, afntsm, case 1: the estimate's
    lengths varying in time), median of 3 after a warm-up run, and where a step's time goes: the
    loop's parts, each alone in a loop of its own over the same 20 001 steps (MuJoCo's kinematics
    and step on the run's torques; Pinocchio's length scale and kinematics on the run's states;
    the compiled loop step, `arms.arm_loop_step`, on the kinematics those gave) and an empty loop
    of as many steps; the rest of the run's time is the loop's own Python."""
    import mujoco

    from tde_core.arms import ArmPlant, arm_law, arm_loop_step, arm_scenario, simulate_arm
    from tde_core.laws import layout as ly
    from tde_core.robot import robot_kinematics
    from tde_core.trajectory import reference_samples

    scenario, duration = arm_scenario("panda", "1"), 20.0
    simulate_arm("panda", "afntsm", scenario, 0.5)  # load the kernels
    log = None

    def run():
        nonlocal log
        log = simulate_arm("panda", "afntsm", scenario, duration)

    walls = _timed(run, 3)
    wall = float(np.median(walls))
    steps = len(log.t)
    rows = [
        _row(
            "one 20 s run, Panda on MuJoCo, afntsm",
            "<= 1 s (20x real time)",
            round(wall, 3),
            "s",
            wall <= 1.0,
            f"{duration / wall:.0f}x real time; case 1; {_spread(walls)}",
        )
    ]
    plant = ArmPlant("panda", scenario)
    arm, n, m = plant.arm, plant.n, plant.m
    md, dd = arm.model, arm.data
    ctrl, kinematics_of, step = dd.ctrl, mujoco.mj_kinematics, mujoco.mj_step

    def mujoco_part():
        arm.reset(log.theta[0], log.dtheta[0])
        for tau in log.tau:
            kinematics_of(md, dd)
            ctrl[:] = tau
            step(md, dd, nstep=arm.substeps)

    kin_model = robot_kinematics("panda", length_scale=scenario.length_scale(0.0, n))
    scales = scenario.length_scale(log.t, n)
    kin = np.zeros((steps, ly.N_KIN))

    def pinocchio_part():
        for k in range(steps):
            kin_model.set_length_scale(scales[k])
            row = kin[k]
            kin_model.update(
                log.theta[k],
                log.dtheta[k],
                None,
                row[ly.J_HAT : ly.J_HAT + m * n].reshape(m, n),
                row[ly.JDOT_DTHETA : ly.JDOT_DTHETA + m],
            )

    law = arm_law(plant, "afntsm")
    ref = np.ascontiguousarray(reference_samples(law.trajectory, log.t))
    order, axes, site = np.arange(n), np.arange(m), np.zeros(3)
    diverged = np.zeros(0, dtype=np.int64)
    noise, dist = np.zeros((steps, m)), np.zeros((steps, n))
    out = {k: np.zeros((steps, w)) for k, w in (("theta", n), ("dtheta", n), ("x", m), ("xm", m), ("tau", n))}
    O = np.zeros((steps, ly.N_OUT))
    P, D, times = law.P, law.D, log.t.tolist()
    warnings = dd.warning.number  # the run's own argument types: no compilation in the timing

    def loop_step(k, D):
        return arm_loop_step(
            P, D, times[k], log.theta[k], log.dtheta[k], order, order, site, axes, noise[k], ref[k], kin[k], dist[k],
            warnings, diverged, out["theta"][k], out["dtheta"][k], out["x"][k], out["xm"][k], O[k], out["tau"][k], ctrl,
        )  # fmt: skip

    def loop_part():
        d = D.copy()  # each repetition from the law's initial state
        codes = {loop_step(k, d) for k in range(steps)}
        assert codes == {ly.OK}, codes

    def empty_part():
        for _k in range(steps):
            pass

    loop_step(0, D.copy())  # loads the kernel for these types
    pinocchio_part()  # the kinematics the loop step reads
    # each part timed as the run is, the median of 3, so that one slow moment of the VM in one
    # part does not move the rest
    mj, pin_s, loop_s, empty = (
        float(np.median(_timed(f, 3))) for f in (mujoco_part, pinocchio_part, loop_part, empty_part)
    )
    us = 1e6 / steps
    rest = wall - mj - pin_s - loop_s + 2 * empty  # each part's loop counted an empty loop's time
    own = (
        f"the loop's own Python {rest * us:.1f} us"
        if rest >= 0
        else f"the loop's own Python not resolved (the parts alone took {-rest * us:.1f} us a step more than "
        "the run: the VM's speed changed between the timings)"
    )
    profile = (
        f"per step of the {steps}-step run ({wall * us:.1f} us in all; each part alone, median of 3): "
        f"MuJoCo's kinematics and step {mj * us:.1f} us, Pinocchio's length scale and kinematics "
        f"{pin_s * us:.1f} us, the compiled loop step (logs, law, torque) {loop_s * us:.1f} us, {own}"
    )
    rows[0]["note"] += "; " + profile
    return {"rows": rows, "profiles": {"arms": profile}}


def kernel_profile() -> str:
    """Per-step cost of the compiled plant and law, each alone in a compiled loop, and the threads
    a batch uses (cProfile cannot see inside compiled code)."""
    from bench_kernels import law_loop as _law_loop  # beside this file
    from bench_kernels import plant_loop as _plant_loop
    from tde_core import ArmModel, jit
    from tde_core.integrator import DEFAULT_SUBSTEPS, stage_count
    from tde_core.laws import VARIANTS, make_law
    from tde_core.laws import layout as ly

    n = 100_000
    mp, dist = ArmModel().params, np.zeros((stage_count(DEFAULT_SUBSTEPS), 2))
    lines = []
    for arms in (1, 256):
        _plant_loop(mp, dist, 10, DEFAULT_SUBSTEPS, arms)
        ns = (
            min(_timed(lambda a=arms: _plant_loop(mp, dist, n // a, DEFAULT_SUBSTEPS, a), 3)) / (n // arms * arms) * 1e9
        )
        lines.append(
            f"plant, one control period of one arm ({DEFAULT_SUBSTEPS} RK4 sub-steps, {4 * DEFAULT_SUBSTEPS} "
            f"evaluations of eq 1), {arms} arm(s) stepped together: {ns:.0f} ns"
        )
    for v in VARIANTS:
        law = make_law(v)
        O = np.zeros(ly.N_OUT)
        _law_loop(law.P, law.D.copy(), 10, O)
        ns = min(_timed(lambda law=law, O=O: _law_loop(law.P, law.D.copy(), n, O), 3)) / n * 1e9
        lines.append(f"law step, {v}: {ns:.0f} ns")
    threads = jit.numba.get_num_threads() if jit.numba is not None else 1
    lines.append(
        f"a batch runs its loops on {threads} threads ({os.cpu_count()} cores); on this VM one thread's "
        f"speed varies by up to 2x from run to run"
    )
    return "\n".join(lines)


def _graph_run(
    realtime: bool,
    duration: float,
    env=None,
    cpu_latency_us: int = 0,
    composed: bool = False,
    robot="planar2",
    markers=True,
    live=False,
):
    from tde_analysis.bag import open_bag
    from tde_bringup.graph import run_graph
    from tde_msgs_bridge import contract as c

    out = Path(tempfile.mkdtemp(prefix="tde-bench-")) / "bag"
    cpu: dict = {}  # name -> [(wall, cpu seconds)] while it runs

    def monitor(procs):
        now = time.monotonic()
        for name, p in procs.items():
            used = _cpu_s(p.pid)
            if used is not None and p.poll() is None:
                cpu.setdefault(name, []).append((now, used))

    res = run_graph(
        "afntsm",
        "1",
        duration,
        out,
        realtime=realtime,
        env=env,
        timeout=600,
        monitor=monitor,
        cpu_latency_us=cpu_latency_us,
        composed=composed,
        robot=robot,
        markers=markers,
        live=live,
    )
    contents = open_bag(out, [c.SIM_STATUS])  # the other topics' counts need no decoding
    final = json.loads(contents.messages[c.SIM_STATUS][-1][1].data)
    got = contents.counts
    lost = {t: n - got.get(t, 0) for t, n in final["published"].items() if got.get(t, 0) < n}
    res["cpu_share"] = {name: _steady_share(samples) for name, samples in cpu.items()}
    return res, final, lost, out


def _cpu_s(pid: int):
    """utime + stime of a process [s], from /proc."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


def _steady_share(samples):
    """CPU share of one core over the middle of the run (start-up and shutdown left out)."""
    if len(samples) < 5:
        return None
    (w0, c0), (w1, c1) = samples[len(samples) // 4], samples[-2]
    return (c1 - c0) / (w1 - w0) if w1 > w0 else None


def cpu_per_step(res, rate_hz) -> str:
    """The processes' CPU per step in the steady state, from their CPU share and the step rate."""
    shares = {k: v for k, v in res.get("cpu_share", {}).items() if v is not None}
    if not shares or not rate_hz:
        return "CPU per step: not measured"
    per = {k: v / rate_hz * 1e6 for k, v in shares.items()}
    total = sum(per.values())
    return (
        "CPU per step (steady state): "
        + ", ".join(f"{k} {v:.0f} us ({shares[k] * 100:.0f} % of a core)" for k, v in per.items())
        + f"; {total:.0f} us in all, so {os.cpu_count()} cores allow at most {os.cpu_count() * 1e6 / total:.0f} "
        f"steps/s even with no waiting"
    )


def round_trips_us(bag) -> np.ndarray:
    """State -> command latency per answered state, from the bag: the recorder's receive time of
    /tde/reference (published with the state's stamp just before the command) minus that of the
    /joint_states with the same stamp. Commands carry no stamp, so this is the closest observable."""
    from tde_analysis.bag import open_bag
    from tde_msgs_bridge import contract as c

    msgs = open_bag(bag, [c.JOINT_STATES, c.REFERENCE]).messages
    js = {c.stamp_to_ns(m.header.stamp): t for t, m in msgs[c.JOINT_STATES]}
    return np.array([(t - js[s]) / 1e3 for t, m in msgs[c.REFERENCE] if (s := c.stamp_to_ns(m.header.stamp)) in js])


def _latency_note(final) -> str:
    held = final.get("cpu_latency_us")
    return (
        f"the simulator held the CPUs' wake-up latency at <= {held} us (PM QoS)"
        if held is not None
        else "CPU idle states left to the system (no PM QoS request held)"
    )


def _realtime_rows(duration: float, cpu_latency_us: int, label: str = "", composed: bool = False):
    res, final, lost, bag = _graph_run(True, duration, cpu_latency_us=cpu_latency_us, composed=composed)
    tm = final.get("timing", {})
    rtt = round_trips_us(bag)
    tm["rtt_us"] = {q: float(np.percentile(rtt, q)) for q in (50, 99)}
    steps = final["steps"]
    late = final["late"] / max(steps - 1, 1) * 100
    cpu = res["cpu_s"] / max(res["wall_s"], 1e-9) * 100
    rows = [
        _row(
            "real-time rate" + label,
            ">= 999 Hz",
            round(tm.get("rate_hz", 0.0), 1),
            "Hz",
            tm.get("rate_hz", 0) >= 999,
            _latency_note(final),
        ),
        _row(
            "period p99" + label,
            "<= 1.1 ms",
            round(tm["period_us"]["99"] / 1e3, 3),
            "ms",
            tm["period_us"]["99"] <= 1100,
            f"p50 {tm['period_us']['50'] / 1e3:.3f} ms, max {tm['period_us']['100'] / 1e3:.1f} ms",
        ),
        _row(
            "state->command RTT p50" + label,
            "<= 300 us",
            round(tm["rtt_us"][50]),
            "us",
            tm["rtt_us"][50] <= 300,
            f"{rtt.size} of {final['steps']} states answered (the controller keeps only the newest)",
        ),
        _row("state->command RTT p99" + label, "<= 800 us", round(tm["rtt_us"][99]), "us", tm["rtt_us"][99] <= 800),
        _row(
            "late commands" + label,
            "<= 0.1 %",
            round(late, 2),
            "%",
            late <= 0.1,
            f"{final['late']} late, {final['timeouts']} timeouts, {final.get('caught_up', 0)} steps caught up "
            f"after a stall, {final['overruns']} overruns (resyncs) of {steps} steps",
        ),
        _row(
            "messages lost publisher->bag" + label,
            "0",
            sum(lost.values()),
            "messages",
            not lost,
            json.dumps(lost) if lost else "",
        ),
        _row(
            f"graph CPU ({len(res['returncodes'])} processes)" + label,
            "<= 100 % of one core",
            round(cpu),
            "% of a core",
            cpu <= 100,
            f"{res['cpu_s']:.1f} s CPU over {res['wall_s']:.1f} s wall incl. start-up",
        ),
    ]
    return rows, cpu_per_step(res, tm.get("rate_hz"))


def bench_graph(duration=30.0) -> dict:
    """`tde-graph --realtime` as shipped (three processes; the simulator asks for CPU wake-up
    latency 0), the same with the CPUs' idle states left to the system, and `--composed` (the
    simulator and the controller in one process)."""
    rows, per_step = _realtime_rows(duration, 0)
    rows_idle, per_step_idle = _realtime_rows(duration, -1, ", idle states allowed")
    rows_composed, per_step_composed = _realtime_rows(duration, 0, ", composed", composed=True)
    rows += rows_idle + rows_composed
    return {
        "rows": rows,
        "profiles": {
            "graph": f"{per_step}\nidle states allowed: {per_step_idle}\n"
            f"composed: {per_step_composed}\n" + graph_profile()
        }
        if not all(r["met"] for r in rows)
        else {},
    }


def bench_viz(duration=20.0, pairs=2) -> dict:
    """Late commands of `tde-graph --realtime` without the markers, with them (the recorder draws
    them, as shipped), and with them and tde-live serving (no client connected: its best-effort
    readers of every topic), in alternating runs of `duration` s; the medians."""
    settings = {"no markers": (False, False), "markers": (True, False), "markers + live view": (True, True)}
    late = {name: [] for name in settings}
    for _ in range(pairs):
        for name, (markers, live) in settings.items():
            _, final, _, _ = _graph_run(True, duration, markers=markers, live=live)
            late[name].append(final["late"] / max(final["steps"] - 1, 1) * 100)
    rows = [
        _row(
            f"late commands, {name}",
            "<= 0.1 %",
            round(float(np.median(v)), 3),
            "%",
            float(np.median(v)) <= 0.1,
            f"median of {len(v)} real-time runs of {duration:g} s: " + ", ".join(f"{x:.3f}" for x in v),
        )
        for name, v in late.items()
    ]
    return {"rows": rows, "profiles": {}}


_SUBSCRIBER = """
import signal
import rclpy
from sensor_msgs.msg import JointState
from tde_msgs_bridge import contract as c
from tde_msgs_bridge.node_runner import make_executor
rclpy.init()
signal.signal(signal.SIGTERM, signal.SIG_DFL)
node = rclpy.create_node("bench_sub")
node.create_subscription(JointState, "/bench/js", lambda m: None, c.data_reader_qos())
executor = make_executor(node)   # as the nodes spin
while True:
    executor.spin_once(timeout_sec=0.05)
"""


def graph_profile() -> str:
    """Where a graph step's time goes, measured now: the cost of one rclpy publish to a matched
    reliable subscriber, the law and plant cost of one step, and how late this machine wakes a
    bare busy-wait loop."""
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()
    import rclpy
    from sensor_msgs.msg import JointState

    from tde_bringup.wiring import REALTIME_DIAGNOSTICS_DECIMATION
    from tde_core.closed_loop import make_plant_and_law, measurement_of
    from tde_core.scenarios import Scenario
    from tde_msgs_bridge import contract as c
    from tde_msgs_bridge.cpu_latency import request_cpu_latency

    # The subscriber runs in another process, as in the graph (in one process Fast DDS delivers
    # in-process and a publish is ~10x cheaper).
    sub = subprocess.Popen(
        [sys.executable, "-c", _SUBSCRIBER], env=dict(os.environ), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    rclpy.init()
    try:
        node = rclpy.create_node("bench_pub")
        pub = node.create_publisher(JointState, "/bench/js", c.data_qos())
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        msg = c.joint_state_msg(0, 1_000_000, [0.1, 0.2], [0.0, 0.0], [0.0, 0.0])

        def publish_s(n):
            spent = []
            for _ in range(n):  # at about 1 kHz, timing the publish call alone
                t0 = time.perf_counter()
                pub.publish(msg)
                spent.append(time.perf_counter() - t0)
                time.sleep(0.0008)
            return spent

        idle, held, why = [], [], ""
        for _ in range(4):  # in turns, so that a slow spell of the VM does not favour either
            idle += publish_s(300)
            request, why = request_cpu_latency(0)
            if request is not None:
                held += publish_s(300)
                request.release()
        publish_idle = float(np.median(idle)) * 1e6
        publish_held = float(np.median(held)) * 1e6 if held else None
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        sub.terminate()
        sub.wait(10)
    plant, law = make_plant_and_law("afntsm", Scenario("1"))
    plant.warm_up()
    law.warm_up()
    tl = tp = 0.0
    for _ in range(1000):
        out = plant.output()
        a = time.perf_counter()
        tau = law.update(out.t, measurement_of(out))
        b = time.perf_counter()
        plant.advance(tau)
        tl, tp = tl + b - a, tp + time.perf_counter() - b
    late, preempted = [], _preemptions()
    t = time.perf_counter()
    for _ in range(10000):  # 10 s: a floor for any 1 kHz loop here
        t += 0.001
        while time.perf_counter() < t:
            pass
        late.append((time.perf_counter() - t) * 1e3)
    preempted = _preemptions() - preempted
    over = sum(1 for v in late if v > 1.0)
    held_text = f"{publish_held:.0f} us with CPU wake-up latency held at 0" if publish_held is not None else why
    return (
        f"one rclpy publish of a JointState to a reliable subscriber in another process (median): "
        f"{held_text}; {publish_idle:.0f} us with idle states allowed (most of it is waking threads: the "
        f"reader's and Fast DDS's own, see fastdds_profile.xml); per step the simulator publishes 3 "
        f"(+ /clock every 10th) and the controller 4 in lock-step (reference, diagnostics, stamped command, "
        f"command), 3 in real time (+ diagnostics every {REALTIME_DIAGNOSTICS_DECIMATION}th)\n"
        f"one step of the law (afntsm, TDELaw.update): {tl * 1e3:.0f} us; of the plant (Plant.advance): "
        f"{tp * 1e3:.0f} us\n"
        f"a bare 1 kHz busy-wait loop, 10 s alone, wakes late by p50 {np.percentile(late, 50):.3f} ms, "
        f"p99 {np.percentile(late, 99):.2f} ms, max {max(late):.1f} ms on this machine; {over} ticks "
        f"({over / len(late) * 100:.2f} %) over 1 ms late, and Linux preempted it {preempted} times (late ticks "
        f"beyond those were lost to interrupts or to the host not running the VM's vCPU)\n"
        f"three Python processes (two, composed) share {os.cpu_count()} cores"
    )


def _preemptions() -> int:
    """This process's involuntary context switches so far (Linux), or 0 where not readable."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("nonvoluntary_ctxt_switches:"):
                return int(line.split(":")[1])
    except (OSError, ValueError):
        pass
    return 0


# the Panda's lock-step rate against planar2's in the same run (issue 20's target)
ARM_LOCKSTEP_RATIO = 0.8
ARM_PAIRS = 6  # (planar2, Panda) pairs of runs, back to back, an even number: each order as often
ARM_PAIR_S = 5.0  # each run's duration [s]


def bench_lockstep(duration=10.0) -> dict:
    """Lock-step as shipped (three processes), then `--composed`, then ARM_PAIRS pairs of a planar2
    and a Panda-on-MuJoCo run (three processes each, in alternating order), whose rates are
    compared pair by pair. The bag of the first is scored."""
    rows, per_step, bag, rates = [], [], None, []
    for composed in (False, True):
        res, final, lost, out = _graph_run(False, duration, composed=composed)
        rate = final.get("timing", {}).get("rate_hz", 0.0)
        label = ", composed" if composed else ""
        rows.append(
            _row(
                "lock-step steps per second" + label,
                ">= 3000",
                round(rate),
                "steps/s",
                rate >= 3000,
                f"{final['steps']} steps, {sum(lost.values())} messages lost; {_latency_note(final)}",
            )
        )
        per_step.append(("composed: " if composed else "") + cpu_per_step(res, rate))
        bag = bag or out
        rates.append(rate)
    # The ratio on a noisy machine, whose rates drift by 2x within minutes: the two runs of a pair
    # follow each other at once, so that a slow minute slows both rather than one side of the
    # comparison, in alternating order (planar2 first, then the Panda first: a drift within the
    # minute favours neither), and the median of the pairs' ratios is taken.
    planar, panda, order = [], [], []
    for k in range(ARM_PAIRS):
        robots = ("planar2", "panda") if k % 2 == 0 else ("panda", "planar2")
        for robot in robots:
            res_k, final_k, lost_k, _ = _graph_run(False, ARM_PAIR_S, robot=robot)
            rate = final_k.get("timing", {}).get("rate_hz", 0.0)
            if robot == "panda":
                res, final, lost = res_k, final_k, lost_k
                panda.append(rate)
            else:
                planar.append(rate)
        order.append(robots[0])
    ratios = [a / b if b else 0.0 for a, b in zip(panda, planar)]
    ratio = float(np.median(ratios))
    rows.append(
        _row(
            "lock-step Panda (MuJoCo, 7 joints) / planar2 steps per second",
            f">= {ARM_LOCKSTEP_RATIO:g}",
            round(ratio, 3),
            "ratio",
            ratio >= ARM_LOCKSTEP_RATIO,
            f"median of {len(ratios)} pairs of {ARM_PAIR_S:g} s runs back to back, in alternating order; "
            "planar2 and Panda steps/s (the pair's ratio): "
            + "; ".join(
                f"{round(b)} and {round(a)} ({r:.2f}{', Panda first' if first == 'panda' else ''})"
                for a, b, r, first in zip(panda, planar, ratios, order)
            )
            + f"; the last Panda run: {final['steps']} steps, {sum(lost.values())} messages lost",
        )
    )
    per_step.append("panda (its last run): " + cpu_per_step(res, panda[-1]))  # that run's CPU over its own rate
    return {
        "rows": rows,
        "bag": str(bag),
        "profiles": {"lockstep": "\n".join(per_step) + "\n" + graph_profile()}
        if not all(r["met"] for r in rows)
        else {},
    }


def bench_score(bag=None) -> dict:
    """`tde-score BAG` end to end in a fresh process (interpreter start, imports, reading, metrics:
    what a user waits for), and `score_bag` alone in this process; medians of 3."""
    from tde_analysis.bag_run import run_topics
    from tde_analysis.score import default_workers, score_bag

    if bag is None:
        res = bench_lockstep(20.0)
        bag = res["bag"]
    cli = [str(Path(sys.executable).with_name("tde-score")), str(bag)]
    cli_walls = _timed(lambda: subprocess.run(cli, check=True, capture_output=True), 3)
    score_bag(bag, switching=False)
    walls = _timed(lambda: score_bag(bag, switching=False), 3)
    s = score_bag(bag, switching=False)
    cli_wall, wall = float(np.median(cli_walls)), float(np.median(walls))
    counts = s["_run"].counts
    decoded = sum(counts.get(t, 0) for t in run_topics(set(counts), switching=False, joints=False))
    rows = [
        _row(
            "score a 20 s bag (tde-score, new process)",
            "<= 1 s",
            round(cli_wall, 2),
            "s",
            cli_wall <= 1.0,
            f"{s['samples_total']} samples; {_spread(cli_walls)}",
        ),
        _row(
            "score a 20 s bag (score_bag call)",
            "<= 1 s",
            round(wall, 2),
            "s",
            wall <= 1.0,
            f"decoding {decoded} of {sum(counts.values())} messages in {default_workers()} processes; {_spread(walls)}",
        ),
    ]
    profiles = (
        {"score": _cold_score_split(bag) + "\n" + _profile(lambda: score_bag(bag, switching=False))}
        if max(wall, cli_wall) > 1.0
        else {}
    )
    return {"rows": rows, "profiles": profiles}


_COLD_SCORE = """
import sys, time
t0 = time.perf_counter()
from tde_analysis.score import score_bag
from rosbags.rosbag2 import Reader
t1 = time.perf_counter()
from rosbags.typesys import Stores, get_typestore
get_typestore(Stores.ROS2_JAZZY).get_msgdef("geometry_msgs/msg/PoseStamped")
t2 = time.perf_counter()
score_bag(sys.argv[1], switching=False)
t3 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1:.3f} {t3 - t2:.3f}")
"""


def _cold_score_split(bag) -> str:
    """Where a new tde-score process spends its time: imports, the message store, the scoring."""
    res = subprocess.run([sys.executable, "-c", _COLD_SCORE, str(bag)], capture_output=True, text=True, timeout=120)
    try:
        imports, store, work = (float(v) for v in res.stdout.split())
    except ValueError:
        return f"cold split not measured: {res.stderr.strip()[-200:]}"
    return (
        f"a new process: imports (numpy, rosbags) {imports:.2f} s, the Jazzy message store and its first "
        f"decoder {store:.2f} s, reading, decoding and scoring {work:.2f} s"
    )


def _rss_mb(pid: int):
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def bench_soak(minutes=10.0) -> dict:
    """Real-time graph for `minutes`: resident memory of each process after the first minute and at
    the end (growth <= 10 MB per process)."""
    from tde_bringup.graph import run_graph

    duration = minutes * 60.0
    samples: dict = {}
    t0 = time.monotonic()

    def monitor(procs):
        el = time.monotonic() - t0
        for name, p in procs.items():
            rss = _rss_mb(p.pid)
            if rss is None:
                continue
            s = samples.setdefault(name, {})
            if el >= 60.0 and "start" not in s:
                s["start"] = rss
            s["end"] = rss

    out = Path(tempfile.mkdtemp(prefix="tde-soak-")) / "bag"
    res = run_graph("afntsm", "1", duration, out, realtime=True, timeout=duration + 300, monitor=monitor)
    rows = []
    for name, s in sorted(samples.items()):
        if "start" in s:
            growth = s["end"] - s["start"]
            rows.append(
                _row(
                    f"soak {minutes:g} min: {name} memory growth",
                    "<= 10 MB",
                    round(growth, 1),
                    "MB",
                    growth <= 10.0,
                    f"RSS {s['start']:.0f} -> {s['end']:.0f} MB after minute 1",
                )
            )
    rows.append(
        _row(
            f"soak {minutes:g} min: processes ended cleanly",
            "all 0",
            json.dumps(res["returncodes"]),
            "",
            all(c == 0 for c in res["returncodes"].values()),
        )
    )
    return {"rows": rows, "profiles": {}}


def _numba_version() -> str:
    try:
        import numba
    except ImportError:
        return "not installed"
    return numba.__version__


def machine() -> dict:
    return {
        "cpu": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": _numba_version(),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
    }


def markdown(results) -> str:
    m = results["machine"]
    lines = [
        f"Measured {m['date']} on {m['cores']} cores ({m['cpu']}), Python {m['python']}, numpy {m['numpy']}, "
        f"numba {m.get('numba', 'not recorded')}.",
        "",
        "| figure | target | measured | met | note |",
        "|---|---|---|---|---|",
    ]
    for part in PARTS:
        for r in results.get(part, {}).get("rows", []):
            lines.append(
                f"| {r['figure']} | {r['target']} | {r['measured']} {r['unit']} | "
                f"{'yes' if r['met'] else '**no**'} | {r['note']} |"
            )
    for part in PARTS:
        for name, prof in results.get(part, {}).get("profiles", {}).items():
            lines += ["", f"Profile, {name}:", "```", prof, "```"]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="bench/bench.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("parts", nargs="*", metavar="PART", help=f"any of {', '.join(PARTS)} (default: all)")
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--markdown", metavar="FILE")
    ap.add_argument("--graph-duration", type=float, default=30.0)
    ap.add_argument("--soak-minutes", type=float, default=10.0)
    args = ap.parse_args(argv)
    bad = [p for p in args.parts if p not in PARTS]
    if bad:
        ap.error(f"unknown part(s) {', '.join(bad)}; valid: {', '.join(PARTS)}")
    results = {"machine": machine()}
    bag = None
    for part in args.parts or PARTS:
        print(f"tde-bench: {part} ...", file=sys.stderr, flush=True)
        if part == "inprocess":
            results[part] = bench_inprocess()
        elif part == "arms":
            results[part] = bench_arms()
        elif part == "graph":
            results[part] = bench_graph(args.graph_duration)
        elif part == "viz":
            results[part] = bench_viz()
        elif part == "lockstep":
            results[part] = bench_lockstep(20.0)
            bag = results[part].pop("bag")
        elif part == "score":
            results[part] = bench_score(bag)
        elif part == "soak":
            results[part] = bench_soak(args.soak_minutes)
        for r in results[part]["rows"]:
            print(
                f"  {r['figure']:<34} target {r['target']:<24} measured {r['measured']} {r['unit']}"
                f"{'' if r['met'] else '   MISSED'}  {r['note']}",
                flush=True,
            )
    md = markdown(results)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(results, indent=2))
    if args.markdown:
        Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
        Path(args.markdown).write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

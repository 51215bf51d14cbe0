"""The simulator node: tde_core.Plant at 1 kHz over ROS.

Lock-step (default): state k is published; step k -> k+1 happens only when
the command computed from state k has arrived. Deterministic, as fast as the
loop allows. Real-time (`lockstep:=false`): a wall-clock 1 kHz loop that
holds the last command, counts late/missing commands, and applies zero torque
when no command came for `command_timeout_s`. When the process was not run for
over a period, it steps at once until simulated time is back on the wall clock
(a real arm does not pause either); behind by over `max_lag_s`, it resyncs
instead and counts an overrun (MuJoCo's `simulate` viewer does the same).
"""

from __future__ import annotations

import re
import sys
import threading
import time
import uuid

import numpy as np

from tde_msgs_bridge.ros_env import apply_ros_defaults
from tde_sim_node.parameters import PARAMETERS, ROBOT_DEFAULT, engine_of, parameters_for


class TickStats:
    """Rate and period percentiles over a whole run in constant memory (a 10 us histogram to 200 ms)."""

    BIN_US, BINS = 10.0, 20001

    def __init__(self):
        self.hist = np.zeros(self.BINS, np.int64)
        self.first = self.last = None
        self.count = 0
        self.max_us = 0.0

    def add(self, t: float) -> None:
        if self.last is not None:
            us = (t - self.last) * 1e6
            self.hist[min(int(us / self.BIN_US), self.BINS - 1)] += 1
            self.max_us = max(self.max_us, us)
        else:
            self.first = t
        self.last = t
        self.count += 1

    def percentile(self, q: float) -> float:
        cum = np.cumsum(self.hist)
        return float((np.searchsorted(cum, q / 100.0 * cum[-1]) + 0.5) * self.BIN_US)

    def summary(self) -> dict:
        if self.count < 3:
            return {}
        wall = self.last - self.first
        return {
            "wall_s": wall,
            "rate_hz": (self.count - 1) / wall,
            "period_us": {50: self.percentile(50), 99: self.percentile(99), 100: self.max_us},
        }


apply_ros_defaults()  # before rclpy is imported: the ROS environment defaults
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402

import tde_description  # noqa: E402
from tde_core.kinematics import inverse_kinematics  # noqa: E402
from tde_core.model import ArmModel  # noqa: E402
from tde_core.plant import Plant  # noqa: E402
from tde_core.scenarios import READINGS, make_scenario  # noqa: E402
from tde_core.stepping import CATCH_UP, RealTimeStepping  # noqa: E402
from tde_core.trajectory import circle  # noqa: E402
from tde_core.validation import (  # noqa: E402
    require_choice,
    require_int,
    require_nonnegative,
    require_positive,
    require_vector,
)
from tde_msgs_bridge import contract as c  # noqa: E402
from tde_msgs_bridge.node_runner import CPU_LATENCY_SPEC, hold_cpu_latency, steady_timer  # noqa: E402
from tde_msgs_bridge.ownership import OWNERSHIP_CHECK_S, conflict, problem_text  # noqa: E402
from tde_msgs_bridge.parameters import declare, describe  # noqa: E402


def validate_sim_params(g):
    """Every start-up parameter, with what was wrong and what is valid (ValueError)."""
    for name in ("duration_s", "period_s", "command_timeout_s", "startup_timeout_s", "max_lag_s"):
        require_positive(name, g[name], PARAMETERS[name].high)
    for name, low in (("substeps", 0), ("clock_decimation", 1), ("expected_subscribers", 0), ("seed", 0)):
        require_int(name, g[name], low, PARAMETERS[name].high)
    require_nonnegative("startup_settle_s", g["startup_settle_s"], PARAMETERS["startup_settle_s"].high)
    c.validate_joints(g["joints"], tde_description.DESCRIPTIONS[g["robot"]].n)
    require_choice("reading", g["reading"], READINGS)
    if float(g["command_timeout_s"]) < 2.0 * float(g["period_s"]):
        raise ValueError(
            f"command_timeout_s must be at least 2 periods ({2.0 * float(g['period_s'])} s): "
            f"a shorter one zeroes the torque between commands; got {g['command_timeout_s']}"
        )


def validate_engine_scenario(g, engine: str) -> None:
    """What MuJoCo cannot simulate (ValueError): its arm keeps its URDF, so case 1's varying plant
    lengths (reading plant) are the native planar2 model's; on MuJoCo each case stands alone
    (tde_core.arms.ArmScenario), without `cumulative`."""
    if engine != "mujoco":
        return
    if g["cumulative"]:
        raise ValueError(
            f"cumulative is the native planar2 scenarios' option; on MuJoCo ({g['robot']}) each case stands alone"
        )
    if g["robot"] == ROBOT_DEFAULT and g["case"] == "1" and g["reading"] == "plant":
        raise ValueError(
            "case 1 with reading plant varies the arm's link lengths, which only the native engine does; "
            "planar2 on MuJoCo takes reading:=estimate (the controller's estimate varies)"
        )


STAMP_CLOCKS = ("sim", "wall")
NATIVE_SUBSTEPS = 10  # RK4 sub-steps per period of the native engine (the paper's runs)


def arm_initial_theta(g) -> np.ndarray | None:
    """initial_theta for an arm on MuJoCo: as given (use_default_initial_state false), or at rest
    on its reference's start + initial_offset (inverse kinematics from its start posture on the
    description's kinematics); None: on the reference's start (ArmPlant's default)."""
    from tde_core.arms import arm_reference, inverse_kinematics, start_posture
    from tde_core.robot import robot_kinematics
    from tde_core.trajectory import reference_samples

    d = tde_description.DESCRIPTIONS[g["robot"]]
    if not g["use_default_initial_state"]:
        high = PARAMETERS["initial_theta"].high
        return require_vector("initial_theta", g["initial_theta"], d.n, low=-high, high=high)
    high = PARAMETERS["initial_offset"].high
    offset = require_vector("initial_offset", g["initial_offset"], d.m, low=-high, high=high)
    if not offset.any():
        return None
    model = robot_kinematics(g["robot"])
    start = start_posture(g["robot"], model)
    x0 = reference_samples(arm_reference(g["robot"], model.position(np.asarray(d.home, float))), [0.0])[0, : d.m]
    try:
        return inverse_kinematics(model, x0 + offset, start)
    except ValueError as exc:
        raise ValueError(f"initial_offset {offset.tolist()} m puts the start out of reach: {exc}") from None


def initial_theta(g, scenario) -> np.ndarray | None:
    """The joint angles at the start: `initial_theta` as given, or (use_default_initial_state) at
    rest, elbow up, on x_d(0) + initial_offset under the arm's own kinematics; None: on x_d(0),
    Plant's default. ValueError naming what is wrong (an offset out of the arm's reach)."""
    high = PARAMETERS["initial_theta"].high
    if not g["use_default_initial_state"]:
        return require_vector("initial_theta", g["initial_theta"], 2, low=-high, high=high)
    high = PARAMETERS["initial_offset"].high
    offset = require_vector("initial_offset", g["initial_offset"], 2, low=-high, high=high)
    if not offset.any():
        return None
    x0 = circle().sample(0.0)[0] + offset
    lengths = scenario.plant_lengths(0.0, ArmModel().link_lengths)
    try:
        return inverse_kinematics(lengths, x0, "up")
    except ValueError as exc:
        raise ValueError(
            f"initial_offset {offset.tolist()} m puts the start {x0.tolist()} out of reach: {exc}"
        ) from None


def robot_description(joints, robot: str = ROBOT_DEFAULT) -> str:
    """The simulated arm's URDF with its movable joints named as /joint_states names them (the
    `joints` parameter), so that a robot_state_publisher or a viewer matches them. planar2 on the
    native engine is eqs 42-44 of the paper, whose kinematics and inertias are its URDF's (Table
    1); the gravity of eq 43 differs from the URDF's rigid bodies' (docs/arms.md)."""
    names = dict(zip(tde_description.DESCRIPTIONS[robot].joint_names, joints, strict=True))
    # every joint at once: renaming one after the other would merge two names that trade places
    return re.sub(
        r'<joint name="([^"]*)"',
        lambda m: f'<joint name="{names.get(m.group(1), m.group(1))}"',
        tde_description.urdf_text(robot),
    )


class Simulator(Node):
    def __init__(self):
        super().__init__("simulator")
        # the arm first: the per-joint defaults of the other parameters are its description's
        robot = declare(self, {"robot": PARAMETERS["robot"]})["robot"]
        require_choice("robot", robot, tde_description.ROBOTS)
        specs = parameters_for(robot)
        # `case` takes nominal, 1, 2, 3: typed dynamically so that `-p case:=1` works.
        g = {"robot": robot, **declare(self, {k: v for k, v in specs.items() if k != "robot"})}
        case = g["case"] = str(g["case"])
        validate_sim_params(g)
        self.engine = engine_of(robot, g["engine"])
        validate_engine_scenario(g, self.engine)
        self.stamp_clock = require_choice("stamp_clock", g["stamp_clock"], STAMP_CLOCKS)
        substeps = int(g["substeps"]) or None  # 0: the engine's own
        if self.engine == "native":
            scenario = make_scenario(case, g["reading"], int(g["seed"]), cumulative=g["cumulative"])
            self.plant = Plant(
                ArmModel(),
                scenario,
                period=float(g["period_s"]),
                substeps=substeps or NATIVE_SUBSTEPS,
                initial_theta=initial_theta(g, scenario),
            )
        else:
            from tde_core.arms import ArmPlant, arm_scenario

            self.plant = ArmPlant(
                robot,
                arm_scenario(robot, case, int(g["seed"])),
                period=float(g["period_s"]),
                substeps=substeps,
                initial_theta=arm_initial_theta(g),
            )
        self.plant.warm_up()  # load the compiled integrator before the run starts
        self.g = g
        self.n_joints = tde_description.DESCRIPTIONS[robot].n
        self.joints = list(g["joints"])
        self.effort_limit = require_vector(
            "actuator_effort_limit",
            g["actuator_effort_limit"],
            self.n_joints,
            positive=True,
            high=PARAMETERS["actuator_effort_limit"].high,
        )
        self.cpu_latency = hold_cpu_latency(self)  # -1: leave idle states alone; 0: keep CPUs polling
        describe(self, {**specs, "cpu_latency_us": CPU_LATENCY_SPEC})  # every check passed
        self.n_steps = int(round(float(g["duration_s"]) / self.plant.period))
        q = c.data_qos()
        self.pub_js = self.create_publisher(JointState, c.node_topic(c.JOINT_STATES), q)
        self.pub_pose = self.create_publisher(PoseStamped, c.node_topic(c.EE_POSE), q)
        self.pub_true = self.create_publisher(PoseStamped, c.node_topic(c.EE_POSE_TRUE), q)
        self.pub_clock = self.create_publisher(Clock, c.node_topic(c.CLOCK), c.clock_qos())
        self.pub_status = self.create_publisher(String, c.node_topic(c.SIM_STATUS), c.status_qos())
        # the arm's URDF, once and latched, as a ROS driver publishes its robot's (robot_state_publisher
        # and visualisers take it from there)
        self.pub_description = self.create_publisher(String, c.node_topic(c.ROBOT_DESCRIPTION), c.status_qos())
        self.pub_description.publish(String(data=robot_description(self.joints, robot)))
        self.create_subscription(Float64MultiArray, c.node_topic(c.COMMANDS), self.on_command, c.data_reader_qos())
        # lock-step: a controller's protective stop (it answers no state) ends the run
        self.create_subscription(DiagnosticArray, c.node_topic(c.HEALTH), self.on_health, c.status_qos())
        self.pub_health = self.create_publisher(DiagnosticArray, c.node_topic(c.HEALTH), c.status_qos())
        # one message per topic, filled again for every step (publish() serializes at once)
        self.msg_js, self.msg_pose, self.msg_true = JointState(), PoseStamped(), PoseStamped()
        self.tau = np.zeros(self.n_joints)  # command being applied
        self.last_valid = np.zeros(self.n_joints)
        self.counts = {
            "commands": 0,
            "rejected": 0,
            "late": 0,
            "timeouts": 0,
            "overruns": 0,
            "caught_up": 0,
            "unsolicited": 0,
            "clamped": 0,
            "publish_errors": 0,
        }
        self.published = 0
        self.health = c.HealthReport(
            self.get_fully_qualified_name(),
            c.SIMULATOR_HARDWARE_ID,
            warn_on=("rejected", "late", "timeouts", "overruns", "unsolicited", "clamped", "publish_errors"),
            rate_of="steps",
        )
        self.state, self.fault = "waiting for its subscribers", None
        steady_timer(self, c.HEALTH_PERIOD_S, self.publish_health)
        self.awaiting = False
        self.tick_stats = TickStats()  # periods between /joint_states publishes, constant memory
        self.clock_published = 0
        self.clock_every = max(1, int(g["clock_decimation"]))
        self.progress_every = max(1, int(round(1.0 / self.plant.period)))  # one line per simulated second
        self.started = False
        self.stamp_steps = 0  # periods from the stamps' epoch to the run's start (stamp_clock wall)
        self.done = threading.Event()
        self.result = 0
        self.last_command_wall = None
        self.t_start = time.monotonic()
        self.ready_since = None
        # names this run in every status: a controller takes a state stamped back in time as a
        # new run only once a new run id was announced; the recorder and the scorer take the
        # final status only from the run that started
        self.run_id = uuid.uuid4().hex
        # steady: with use_sim_time the ROS clock would wait for the /clock this node publishes
        self.wait_timer = steady_timer(self, 0.05, self.try_start)
        # One owner per command and state topic (ownership.py): a second publisher of either
        # ends the run with an error naming the nodes, as a drive faults on a second master.
        steady_timer(self, OWNERSHIP_CHECK_S, self.check_ownership)

    def check_ownership(self):
        if self.done.is_set():
            return
        found = conflict(self, (c.COMMANDS, c.JOINT_STATES))
        if found:
            problem = problem_text(*found)
            self.get_logger().error(f"fault: {problem}; the run ends")
            # named in the final status too: the controller, whose discovery may show the second
            # publisher only after this node has left the graph, stops on the report
            self.finish("error", reason=problem, ownership={"topic": found[0], "nodes": found[1]})

    def publish_health(self):
        """/diagnostics once a second: the run's state, steps and counters (rate: steps/s)."""
        counts = {"steps": self.published, **self.counts}
        self.pub_health.publish(self.health.msg(self.get_clock().now().to_msg(), counts, self.fault, self.state))

    def on_health(self, msg):
        """In lock-step the next step waits for a command; a controller in a protective stop
        sends none until it is reset, so the run ends with an error that names its fault."""
        if not (self.g["lockstep"] and self.started) or self.done.is_set():
            return
        for st in msg.status:
            if st.hardware_id == c.CONTROLLER_HARDWARE_ID and st.level == DiagnosticStatus.ERROR:
                self.get_logger().error(f"{st.name}: {st.message}; the lock-step run ends")
                self.finish("error", reason=f"{st.name}: {st.message}")
                return

    # -- start-up: wait until the graph is connected ---------------------
    def try_start(self):
        n = int(self.g["expected_subscribers"])
        # n subscribers: the controller (and the recorder when n >= 2) on our topics and on the
        # controller's. Graph counts come slightly before DDS matching, hence the settle time.
        # Our own writers' counts are matched readers; the controller checks its writers the same
        # way before it subscribes to /joint_states (its expected_subscribers).
        ready = (
            self.pub_js.get_subscription_count() >= n
            # with brakes the states flow before any controller is up, as a real arm's driver's do
            and (self.g["brake"] or self.count_publishers(c.node_topic(c.COMMANDS)) >= 1)
            and self.count_subscribers(c.node_topic(c.COMMANDS)) >= n
            and self.count_subscribers(c.node_topic(c.REFERENCE)) >= n - 1
            and all(pub.get_subscription_count() >= n - 1 for pub in (self.pub_true, self.pub_pose, self.pub_clock))
        )
        if ready and self.ready_since is None:
            self.ready_since = time.monotonic()
        if not ready:
            self.ready_since = None
        if not ready or time.monotonic() - self.ready_since < float(self.g["startup_settle_s"]):
            if time.monotonic() - self.t_start > float(self.g["startup_timeout_s"]):
                self.wait_timer.cancel()
                self.get_logger().error(f"no controller/recorder connected within {self.g['startup_timeout_s']} s")
                self.finish("error", reason="start-up timeout")
            return
        self.wait_timer.cancel()
        self.started = True
        if self.stamp_clock == "wall":  # stamps from the wall clock now, on the period's grid
            self.stamp_steps = time.time_ns() // self.plant.period_ns
        self.get_logger().info(
            f"starting {self.n_steps} steps, case {self.g['case']}, "
            f"{'lock-step' if self.g['lockstep'] else 'real-time'}"
        )
        self.pub_status.publish(
            c.status_msg("running", steps=self.n_steps + 1, run_id=self.run_id, scenario=self.scenario_doc())
        )
        self.state = "running"
        self.publish_health()
        if self.g["lockstep"]:
            self.publish_state()
        # real-time: main() runs realtime_loop once started

    def scenario_doc(self) -> dict:
        """What the run simulates, for the bag (a report's title names the seed)."""
        doc = {k: self.g[k] for k in ("case", "reading", "cumulative", "seed", "robot")} | {"engine": self.engine}
        if self.engine == "mujoco" and self.g["robot"] != ROBOT_DEFAULT:
            doc["reading"] = "estimate"  # ArmScenario's case 1 varies the controller's estimate
        return doc

    def publish_state(self):
        try:
            self._publish_state()
        except Exception as exc:  # rclpy.RCLError: a dead reader must not take the simulator down
            self.counts["publish_errors"] += 1
            self.get_logger().warn(f"publish failed: {exc}", throttle_duration_sec=1.0)

    def _publish_state(self):
        out = self.plant.output()
        k, pns = out.k + self.stamp_steps, self.plant.period_ns
        # The controller's inputs first: they start its step; the rest goes out while it computes.
        self.awaiting = True
        self.pub_pose.publish(c.pose_msg(k, pns, out.x_measured, self.msg_pose))
        self.pub_js.publish(c.joint_state_msg(k, pns, out.theta, out.dtheta, self.tau, self.joints, self.msg_js))
        self.tick_stats.add(time.perf_counter())
        self.published += 1
        self.pub_true.publish(c.pose_msg(k, pns, out.x_true, self.msg_true))
        if self.stamp_clock == "sim" and k % self.clock_every == 0:
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = c.stamp_of_step(k, pns)
            self.pub_clock.publish(clock)
            self.clock_published += 1

    # -- commands ----------------------------------------------------------
    def on_command(self, msg):
        try:
            tau = c.command_array(msg, self.n_joints)
            limited = c.saturate(tau, self.effort_limit)  # actuator saturation
            if limited is not tau:
                self.counts["clamped"] += 1
                tau = limited
            self.last_valid = tau
            self.last_command_wall = time.monotonic()  # only a valid command holds off the timeout
        except ValueError as exc:
            self.counts["rejected"] += 1
            self.get_logger().warn(f"rejected command: {exc}", throttle_duration_sec=1.0)
            tau = self.last_valid
        self.counts["commands"] += 1
        if not self.started or not self.g["lockstep"] or self.done.is_set():
            return
        if not self.awaiting:  # lock-step: one command per published state, no more
            self.counts["unsolicited"] += 1
            return
        self.awaiting = False
        if self.plant.k >= self.n_steps:  # the command of the last state: not applied
            self.finish("finished")
            return
        self.step(tau)
        if not self.done.is_set():  # a numerical blow-up ended the run: no state after its status
            self.publish_state()

    def step(self, tau, braked=False):
        self.tau = np.asarray(tau, float)
        try:
            if braked:
                self.plant.hold()
            else:
                self.plant.advance(self.tau)
        except FloatingPointError as exc:  # MuJoCo found the state diverged (tde_core.mujoco_engine)
            self.get_logger().error(f"numerical blow-up at t = {self.plant.time(self.plant.k):.3f} s: {exc}")
            self.finish("error", reason="numerical blow-up", t=self.plant.time(self.plant.k))
            return
        if self.plant.k % self.progress_every == 0:
            self.get_logger().info(f"progress {self.plant.k}/{self.n_steps} steps")
        if not (c.all_finite(self.plant.state.theta) and c.all_finite(self.plant.state.dtheta)):
            self.get_logger().error(f"numerical blow-up at t = {self.plant.time(self.plant.k):.3f} s")
            self.finish("error", reason="numerical blow-up", t=self.plant.time(self.plant.k))

    # -- real time -----------------------------------------------------------
    CATCH_UP_EVENTS = 4  # events run before each step of a catch-up (spin_once(0) each)

    def realtime_loop(self, executor, stop):
        """Wall-clock ticks in this (the executor's) thread: commands are taken between ticks."""
        period = self.plant.period
        self.publish_state()
        # The wall clock starts once the controller answered state 0 (a real arm waits on its
        # brakes until the controller is up), so start-up latency is not a free fall.
        # With brakes, it holds the arm instead and the states flow from the start.
        deadline = time.monotonic() + float(self.g["startup_timeout_s"])
        while not self.g["brake"] and self.counts["commands"] == 0 and not stop and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        if not self.g["brake"] and self.counts["commands"] == 0:
            self.finish("error", reason="no first command")
            return
        policy = RealTimeStepping(period, self.g["max_lag_s"], self.g["command_timeout_s"], self.counts)
        policy.start(time.monotonic())
        seen = 0
        while not self.done.is_set() and not stop and self.plant.k < self.n_steps:
            tick = policy.advance()
            while (remaining := tick - time.monotonic()) > 0:
                executor.spin_once(timeout_sec=remaining)
            if policy.at_tick(time.monotonic()) == CATCH_UP:
                # Behind by over a period (this process was not run): step now. First run what is
                # ready: a controller in this process (composed) needs 2 events per step and its
                # command 1; starved, it would let the command time out.
                for _ in range(self.CATCH_UP_EVENTS):
                    executor.spin_once(timeout_sec=0.0)
            got, seen = self.counts["commands"] > seen, self.counts["commands"]
            now = time.monotonic()
            tau = policy.command(now, got, self.last_command_wall, self.last_valid)
            timed_out = self.last_command_wall is None or now - self.last_command_wall > policy.command_timeout
            self.step(tau, braked=self.g["brake"] and timed_out)
            if not self.done.is_set():
                self.publish_state()
        if not self.done.is_set() and not stop:
            # the command of the last state, then finish
            deadline = time.monotonic() + 0.1
            while self.counts["commands"] <= seen and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.01)
            self.finish("finished")

    def finish(self, state, **info):
        if self.done.is_set():
            return
        n = self.published
        published = {
            c.JOINT_STATES: n,
            c.EE_POSE: n,
            c.EE_POSE_TRUE: n,
            c.CLOCK: self.clock_published,
            c.ROBOT_DESCRIPTION: 1,
            c.COMMANDS: self.counts["commands"],
        }
        # For the recorder's drain: our own topics and the commands we received, exactly. In
        # lock-step every command answers one state, after its reference and stamped command, so
        # those count as many; in real time the controller also commands without a state (its
        # watchdog's ramp to zero), so nothing is claimed for them.
        if self.g["lockstep"]:
            published[c.REFERENCE] = published[c.COMMAND_STAMPED] = self.counts["commands"]
        timing = self.tick_stats.summary()
        held = self.cpu_latency is not None and self.cpu_latency.held
        # the last health report goes out before the final status: the recorder stops once that
        # status and the messages it counts have come
        self.state = state
        if state != "finished":
            self.fault = f"run ended with {state}: {info.get('reason', '')}".rstrip(": ")
        self.publish_health()
        self.pub_status.publish(
            c.status_msg(
                state,
                run_id=self.run_id,
                published=published,
                steps=n,
                timing=timing,
                cpu_latency_us=self.cpu_latency.max_us if held else None,
                **self.counts,
                **info,
            )
        )
        self.get_logger().info(f"{state}: {n} states published, {self.counts}")
        self.result = 0 if state == "finished" else 1
        self.done.set()

    # -- the hooks of node_runner.run_nodes ------------------------------------
    drain_s = 0.3  # after the stop, let the final status go out

    def after_spin(self, executor, stop):
        if self.done.is_set():
            stop.set("run ended")
        elif self.started and not self.g["lockstep"]:
            self.realtime_loop(executor, stop)

    def before_shutdown(self, reason):
        if not self.done.is_set():
            self.finish("error", reason=f"stopped by {reason}")

    @property
    def exit_code(self) -> int:
        return self.result


def make_node():
    """The simulator node, with the parameters given to rclpy.init: for `main`, and for
    tde_bringup.container, which runs it beside other nodes in one process."""
    return Simulator()


def main(args=None):
    apply_ros_defaults()
    from tde_msgs_bridge.node_runner import run_nodes

    return run_nodes([("simulator: invalid parameter", make_node)], args)


if __name__ == "__main__":
    sys.exit(main())

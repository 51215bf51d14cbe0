"""The controller node: tde_core.controller.TDEController (a TDE law with its time base, restarts,
torque source and effort limit) fed by /joint_states (+ /ee_pose for the task-space laws), writing
/effort_controller/commands; this module is the ROS glue (parameters, pairing of the inputs,
watchdog, publishing).

`variant` picks the law; every gain of that law is a parameter with the
paper's default. A gain changed at run time is validated (rejected with the
reason on error); an accepted change rebuilds the law, restarting the TDE
history from the current state with tau(t-L) = the last command (no torque
step) and the adaptive states from their initial values.
"""

from __future__ import annotations

import array
import math
import sys
import time

from tde_controller_node.parameters import PARAMETERS, ROBOT_DEFAULT, law_parameters, parameters_for
from tde_core.controller import SAFETY_DEFAULTS, START_DEFAULTS
from tde_core.plausibility import PLAUSIBILITY_DEFAULTS
from tde_msgs_bridge.ros_env import apply_ros_defaults


def trajectory_arrays(msg, origin_ns: int, now_s: float):
    """(times [s, the controller's], points, velocities or None, accelerations or None) of a
    MultiDOFJointTrajectory: the first transform of each point; the header stamp is when
    time_from_start counts from (zero: now). ValueError naming what is wrong."""
    if not msg.points:
        raise ValueError("the trajectory has no points")
    start_ns = c.stamp_to_ns(msg.header.stamp)
    start = now_s if start_ns == 0 else (start_ns - origin_ns) / 1e9
    times, points, velocities, accelerations = [], [], [], []
    for i, point in enumerate(msg.points):
        if len(point.transforms) < 1:
            raise ValueError(f"point {i} has no transform")
        times.append(start + point.time_from_start.sec + point.time_from_start.nanosec * 1e-9)
        points.append([point.transforms[0].translation.x, point.transforms[0].translation.y])
        velocities.append([point.velocities[0].linear.x, point.velocities[0].linear.y] if point.velocities else None)
        accelerations.append(
            [point.accelerations[0].linear.x, point.accelerations[0].linear.y] if point.accelerations else None
        )
    if times[0] <= now_s:
        raise ValueError(f"its first point, at t = {times[0]:.6g} s, is not after the current time {now_s:.6g} s")

    def all_or_none(rows, what):
        if all(r is None for r in rows):
            return None
        if any(r is None for r in rows):
            raise ValueError(f"{what} are given for some points only: give them for all or for none")
        return rows

    return times, points, all_or_none(velocities, "velocities"), all_or_none(accelerations, "accelerations")


apply_ros_defaults()  # before rclpy is imported: the ROS environment defaults
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rcl_interfaces.msg import SetParametersResult  # noqa: E402
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy  # noqa: E402
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from trajectory_msgs.msg import MultiDOFJointTrajectory  # noqa: E402

import tde_description  # noqa: E402
from tde_core.controller import (  # noqa: E402
    ON_BAD_INPUT,
    TORQUE_SOURCES,
    TDEController,
    validate_safety,
    validate_start,
)
from tde_core.laws import VARIANTS  # noqa: E402
from tde_core.laws.layout import flat_internals  # noqa: E402
from tde_core.plausibility import as_settings, validate_plausibility  # noqa: E402
from tde_core.references import REFERENCES, reference_of, trajectory_problem, workspace_problem  # noqa: E402
from tde_core.scenarios import READINGS, make_scenario  # noqa: E402
from tde_core.validation import require_choice, require_int, require_nonnegative, require_positive  # noqa: E402
from tde_msgs_bridge import contract as c  # noqa: E402
from tde_msgs_bridge.inputs import SYNCS, InputPairing  # noqa: E402
from tde_msgs_bridge.node_runner import CPU_LATENCY_SPEC, hold_cpu_latency, steady_timer  # noqa: E402
from tde_msgs_bridge.ownership import (  # noqa: E402
    CLAIM_SETTLE_S,
    OWNERSHIP_CHECK_S,
    UNNAMED,
    conflict,
    named,
    ownership_problem,
    problem_text,
    publisher_nodes,
)
from tde_msgs_bridge.parameters import declare, describe  # noqa: E402

# the references of an arm other than planar2 (the others' workspace checks are the 2-link arm's)
ARM_REFERENCES = ("circle", "hold")


class Controller(LifecycleNode):
    """A managed node (ROS 2 lifecycle), as a ros2_control controller is: built, it declares its
    parameters; `configure` validates them, builds the law and its topics and claims the command
    topic; `inactive`, it takes states and commands nothing; `activate` starts tracking from the
    measured state; `deactivate` ramps the torque to zero, then commands nothing; `cleanup` and
    `shutdown` release everything. `autostart` (default) configures and activates it at once."""

    def __init__(self):
        super().__init__("controller")
        first = declare(self, {"variant": PARAMETERS["variant"], "robot": PARAMETERS["robot"]})
        self.variant, self.robot = first["variant"], first["robot"]
        if self.variant not in VARIANTS:
            raise ValueError(f"unknown variant {self.variant!r}; valid variants: {', '.join(VARIANTS)}")
        require_choice("robot", self.robot, tde_description.ROBOTS)
        # the arm's description gives the per-joint defaults and the law's Mbar
        self.specs = parameters_for(self.robot)
        self.law_specs = law_parameters(self.variant, self.robot)
        self.gains = declare(self, self.law_specs)
        # `case` takes nominal, 1, 2, 3: typed dynamically so that `-p case:=1` works.
        declare(self, {k: v for k, v in self.specs.items() if k not in ("variant", "robot")})
        self.cpu_latency = hold_cpu_latency(self)  # on a real arm, the process that is sure to run
        self.counts = {
            "updates": 0,
            "bad_input": 0,
            "diagnostics": 0,
            "clamped": 0,
            "rate_limited": 0,
            "safe_commands": 0,
            "watchdog": 0,
            "restarts": 0,
            "unmatched": 0,
            "faults": 0,
            "ignored_stopped": 0,
            "ignored_inactive": 0,
            "gain_changes": 0,
            "torque_fallbacks": 0,
            "activations": 0,
            "targets": 0,
            "trajectories": 0,
            "rejected_references": 0,
        }
        self.core = None  # the law and its limits: built by configure
        self.active = False  # commands only while active
        self.owned = []  # what configure made, released by cleanup
        self.described = False  # descriptors (read-only) go on at the first configure, for good
        self.stop_timer = None  # ramps the torque to zero (a protective stop, a deactivation)
        self.fault_reported = False  # the protective stop was counted and logged
        self.last_inactive_state = None  # the newest state that came while inactive, answered on activate
        self.run_id = None  # the simulator's run, from its /sim/status
        self.run_ended = False  # that run's final status came
        self.stopped_by = None  # the signal or event that is shutting the node down
        self.exit_code, self.claim_failed, self.ownership_fault = 0, None, None
        self.pub_cmd = None  # created once the command topic is claimed (ownership.py)
        self.pub_health = self.create_publisher(DiagnosticArray, c.node_topic(c.HEALTH), c.status_qos())
        self.health = c.HealthReport(
            self.get_fully_qualified_name(),
            c.CONTROLLER_HARDWARE_ID,
            warn_on=(
                "bad_input",
                "clamped",
                "rate_limited",
                "safe_commands",
                "watchdog",
                "unmatched",
                "torque_fallbacks",
            ),
            rate_of="updates",
        )
        steady_timer(self, c.HEALTH_PERIOD_S, self.publish_health)
        self.add_on_set_parameters_callback(self.on_set_parameters)
        if self.get_parameter("autostart").value:
            self.configure_from_parameters()  # a bad value: ValueError, the process exits 2
            self.trigger_configure()
            self.trigger_activate()
        else:
            self.get_logger().info(
                f"variant {self.variant}, unconfigured (autostart false): waiting for configure, then activate"
            )
            self.publish_health()

    # -- the lifecycle ---------------------------------------------------------------
    def on_configure(self, state):
        if self.core is not None:  # autostart configured it already
            return TransitionCallbackReturn.SUCCESS
        try:
            self.configure_from_parameters()
        except ValueError as exc:
            self.get_logger().error(f"configure failed: {exc}")
            self.release()
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        if self.claim_failed:
            self.get_logger().error(f"not activated: {self.claim_failed}")
            return TransitionCallbackReturn.FAILURE
        if self.core.fault is not None:
            reset = f"{self.get_fully_qualified_name()}/reset"
            self.get_logger().error(f"not activated: protective stop ({self.core.fault}); call {reset} first")
            return TransitionCallbackReturn.FAILURE
        self.cancel_ramp()
        self.core.activate()
        self.active = True
        self.counts["activations"] += 1
        self.last_state_wall = None
        self.get_logger().info("active: the next state starts tracking from the measured state")
        self.publish_health()
        pending, self.last_inactive_state = self.last_inactive_state, None
        # the newest state is answered now (a lock-step simulator waits for its command), unless
        # the watchdog would have called it stale
        if pending is not None and (self.state_timeout == 0 or time.monotonic() - pending[0] < self.state_timeout):
            self.compute(*pending[1])
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state):
        self.active = False
        if self.core.fault is None and self.pub_cmd is not None:
            self.core.ramp_down()
            self.start_ramp()
        self.get_logger().info(
            f"inactive: the torque ramps to zero over {self.core.safety['safe_ramp_s']} s, then no command"
        )
        self.publish_health()
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state):
        if self.core is not None and self.core.fault is not None:
            reset = f"{self.get_fully_qualified_name()}/reset"
            self.get_logger().error(f"not cleaned up: protective stop ({self.core.fault}) latched; call {reset} first")
            return TransitionCallbackReturn.FAILURE
        self.finish_ramp()
        self.release()
        self.get_logger().info("unconfigured: law, topics and the command topic's claim released")
        self.publish_health()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        if self.core is not None:
            if self.active and self.core.fault is None and self.pub_cmd is not None:
                self.core.ramp_down()  # from active: the torque ramps to zero first
                self.start_ramp()
            self.finish_ramp()
        self.release()
        return TransitionCallbackReturn.SUCCESS

    def finish_ramp(self):
        """Run a ramp to zero that is under way to its end, here and now: a cleanup or a shutdown
        must not cut it off at a torque (the transition waits safe_ramp_s at most)."""
        if self.stop_timer is None or self.core is None or self.pub_cmd is None:
            return
        self.cancel_ramp()
        period = float(self.gains["period"])
        while (tau := self.core.stop_command(time.monotonic())) is not None:
            self.pub_cmd.publish(c.command_msg(tau, self.msg_cmd))
            time.sleep(period)

    def _LifecycleNodeMixin__on_change_state(self, req, resp):  # noqa: N802 - rclpy's (private) name
        """The change_state service. rclpy raises out of the executor on a transition the current
        state does not offer (activate when unconfigured), which would end the process; it is
        refused here instead, the state unchanged, as rclcpp's lifecycle nodes do."""
        try:
            return super()._LifecycleNodeMixin__on_change_state(req, resp)
        except _rclpy.RCLError as exc:
            self.get_logger().error(f"transition {req.transition.id} {req.transition.label!r} refused: {exc}")
            resp.success = False
            return resp

    def own(self, entity):
        """Keep what configure makes (a publisher, subscription, timer or service) for release."""
        self.owned.append(entity)
        return entity

    def release(self):
        """Undo configure: destroy what it made; the law goes; the command topic is free again."""
        self.active, self.last_inactive_state, self.fault_reported = False, None, False
        self.cancel_ramp()
        destroyers = (self.destroy_timer, self.destroy_subscription, self.destroy_publisher, self.destroy_service)
        for entity in reversed(self.owned):
            any(destroy(entity) for destroy in destroyers)  # each destroys only its own kind
        self.owned, self.core, self.pub_cmd = [], None, None

    def configure_from_parameters(self):
        """Validate every parameter (ValueError naming what is wrong and what is valid), build the
        law and the topics, and start claiming the command topic."""
        self.gains = {k: self.get_parameter(k).value for k in self.law_specs}
        o = {k: self.get_parameter(k).value for k in self.specs if k != "variant"}  # what this arm declared
        case = str(o["case"])
        self.sync = require_choice("sync", o["sync"], SYNCS)
        self.reference_kind = require_choice("reference", o["reference"], REFERENCES)
        self.workspace_margin = require_nonnegative(
            "workspace_margin_m", o["workspace_margin_m"], PARAMETERS["workspace_margin_m"].high
        )
        # recorded on /tde/controller_config for offline replay: what TDEController takes
        self.policy = {
            "effort_limit": list(o["effort_limit"]),
            "trajectory_time": o["trajectory_time"],
            "tde_torque_source": require_choice("tde_torque_source", o["tde_torque_source"], TORQUE_SOURCES),
            "on_bad_input": require_choice("on_bad_input", o["on_bad_input"], ON_BAD_INPUT),
            **validate_safety({k: o[k] for k in SAFETY_DEFAULTS}),
            **validate_start({k: o[k] for k in START_DEFAULTS}),
            **as_settings(
                validate_plausibility(
                    {k: o[k] for k in PLAUSIBILITY_DEFAULTS}, tde_description.DESCRIPTIONS[self.robot].n
                )
            ),
        }
        self.state_timeout = require_nonnegative(
            "state_timeout_s", o["state_timeout_s"], PARAMETERS["state_timeout_s"].high
        )
        if 0.0 < self.state_timeout < 2.0 * float(self.gains["period"]):
            raise ValueError(
                f"state_timeout_s must be 0 (no watchdog) or at least 2 periods "
                f"({2.0 * float(self.gains['period'])} s), got {self.state_timeout}"
            )
        self.input_depth = require_int(
            "input_queue_depth", o["input_queue_depth"], 1, PARAMETERS["input_queue_depth"].high
        )
        self.expected = require_int(
            "expected_subscribers", o["expected_subscribers"], 0, PARAMETERS["expected_subscribers"].high
        )
        self.startup_timeout = require_nonnegative(
            "startup_timeout_s", o["startup_timeout_s"], PARAMETERS["startup_timeout_s"].high
        )
        self.diag_every = require_int(
            "diagnostics_decimation", o["diagnostics_decimation"], 1, PARAMETERS["diagnostics_decimation"].high
        )
        arm = self.robot != ROBOT_DEFAULT
        description = tde_description.DESCRIPTIONS[self.robot]
        self.joints = list(c.validate_joints(o["joints"], description.n))
        require_choice("reading", o["reading"], READINGS)
        urdf_order = list(description.joint_names)
        if arm and sorted(self.joints) == sorted(urdf_order) and self.joints != urdf_order:
            # the law's joint i is the URDF's: its own names in another order would swap torques
            raise ValueError(
                f"joints {self.joints} are {self.robot}'s URDF joints in another order; the law takes them in "
                f"the URDF's order {urdf_order} (other names are a driver's, mapped in that order)"
            )
        if arm:
            if self.reference_kind not in ARM_REFERENCES:
                raise ValueError(
                    f"reference {self.reference_kind} is for the paper's planar2 arm; on {self.robot} the "
                    f"reference is one of {', '.join(ARM_REFERENCES)} (its circle, or the pose held)"
                )
            if o["cumulative"]:
                raise ValueError(
                    f"cumulative is the paper's planar2 scenarios' option; on {self.robot} each case stands alone"
                )
            from tde_core.arms import ArmEstimate, arm_scenario

            self.arm = ArmEstimate(self.robot, arm_scenario(self.robot, case))
            self.scenario = None
            self.case, self.reading, self.cumulative = case, "estimate", False
        else:
            self.arm = None
            self.scenario = make_scenario(case, o["reading"], cumulative=o["cumulative"])
            self.case, self.reading, self.cumulative = case, o["reading"], self.scenario.cumulative
        self.trajectory_params = (
            {"reference": self.reference_kind}
            if arm
            else {
                "reference": self.reference_kind,
                **{
                    k: list(o[k]) if k == "trajectory_centre" else o[k]
                    for k in ("trajectory_centre", "trajectory_radius", "trajectory_omega")
                },
            }
        )
        self.core = TDEController(
            self.variant,
            self.gains,
            trajectory=None
            if arm
            else reference_of(
                self.reference_kind, o["trajectory_centre"], o["trajectory_radius"], o["trajectory_omega"]
            ),
            estimated_lengths=None if arm else self.scenario.estimated_lengths(),
            hold_at_start=self.reference_kind in ("hold", "topic"),
            arm=self.arm,
            **self.policy,
        )
        self.core.warm_up()  # load the compiled law before the first state arrives
        if arm:
            self.get_logger().info(
                f"{self.robot}: kinematics from its URDF, length scales "
                f"{self.arm.scenario.length_scale(0.0, self.arm.n).tolist()}"
                + (" varying in time (case 1)" if self.arm.length_scale is not None else "")
            )
        elif self.scenario.estimated_lengths() is not None:
            self.get_logger().warn(
                f"case {case}, reading {o['reading']}: the estimated lengths vary as "
                f"{self.scenario.length_centre} + {self.scenario.length_amplitude} sin(2 pi t); "
                f"l1_hat, l2_hat ({self.gains['l1_hat']}, {self.gains['l2_hat']}) are not used"
            )
        self.needs_pose = self.variant != "joint_ntsm"
        max_joints = require_int("max_joints", o["max_joints"], description.n, PARAMETERS["max_joints"].high)
        self.inputs = InputPairing(
            self.joints,
            self.needs_pose,
            self.sync,
            self.compute,
            self.bad,
            require_positive("pose_max_age_s", o["pose_max_age_s"], PARAMETERS["pose_max_age_s"].high),
            self.unmatched,
            max_joints,
            description.task_axes,
        )
        self.last_state_wall = None
        q = c.data_qos()
        own = self.own
        self.pub_ref = own(self.create_publisher(PoseStamped, c.node_topic(c.REFERENCE), q))
        self.pub_cmd_stamped = own(self.create_publisher(JointState, c.node_topic(c.COMMAND_STAMPED), q))
        self.pub_diag = own(self.create_publisher(JointState, c.node_topic(c.DIAGNOSTICS), q))
        self.pub_config = own(self.create_publisher(String, c.node_topic(c.CONTROLLER_CONFIG), c.status_qos()))
        own(self.create_subscription(String, c.node_topic(c.SIM_STATUS), self.on_sim_status, c.status_qos()))
        own(self.create_service(Trigger, "~/reset", self.on_reset))
        if self.reference_kind == "topic":
            own(self.create_subscription(PoseStamped, "~/target", self.on_target, c.latest_qos(10)))
            own(self.create_subscription(MultiDOFJointTrajectory, "~/trajectory", self.on_trajectory, c.latest_qos(10)))
        # one message per output, filled again at every step
        self.msg_ref, self.msg_cmd, self.msg_diag = PoseStamped(), Float64MultiArray(), JointState()
        self.msg_cmd_stamped = JointState()
        # /tde/diagnostics: the law's internals but the reference (on /tde/reference) and gamma (n x M)
        names, self.diag_index = flat_internals(
            self.variant, self.core.law.joints, self.core.law.axes, exclude=("gamma", "x_d", "theta_d")
        )
        self.diag_names = names + ("compute_time_us",)
        self.publish_config()
        if not self.described:  # every check passed: the start-up parameters are fixed from now on
            describe(self, {**self.specs, **self.law_specs, "cpu_latency_us": CPU_LATENCY_SPEC})
            self.described = True
        # First the command topic is claimed: the command publisher is created only once no other
        # node publishes it (a second controller started by mistake waits here, and never commands).
        # Then the inputs are subscribed to only once the outputs reach their readers
        # (expected_subscribers), so a simulator that waits for its own readers cannot start a run
        # before a recorder hears us.
        self.t_created = time.monotonic()
        self.claim_failed = self.ownership_fault = None
        self.wait_timer = self.claim = None
        self.claim_timer = own(steady_timer(self, 0.05, self.try_claim))
        if self.state_timeout > 0:  # a wall-clock watchdog: sim time stops when the states stop
            own(steady_timer(self, min(0.02, self.state_timeout / 2), self.watchdog))
        # one owner per command and state topic: a second publisher is a fault (ownership.py)
        self.owned_topics = (c.COMMANDS, c.JOINT_STATES) + ((c.EE_POSE,) if self.needs_pose else ())
        own(steady_timer(self, OWNERSHIP_CHECK_S, self.check_ownership))
        self.get_logger().info(f"variant {self.variant} ({', '.join(f'{k}={v}' for k, v in self.gains.items())})")
        self.publish_health()

    def try_claim(self):
        """Create the command publisher once no other node has published the command topic
        for CLAIM_SETTLE_S (discovery of the graph's existing nodes takes a moment). A killed
        controller's publisher stays in the graph until its participant's lease ends."""
        holders = publisher_nodes(self, c.COMMANDS)
        now = time.monotonic()
        if holders:
            self.claim = None
            if now - self.t_created > self.startup_timeout:
                self.claim_failed = (
                    f"{c.COMMANDS} still published by {', '.join(holders)} after "
                    f"startup_timeout_s = {self.startup_timeout} s; this controller never commanded"
                )
                self.get_logger().error(self.claim_failed)
                self.destroy_timer(self.claim_timer)
                self.exit_code = 1
            else:
                self.get_logger().warn(
                    f"waiting to claim {c.COMMANDS}: published by {', '.join(holders)}; "
                    f"one owner per command topic (a killed node's publisher leaves the "
                    f"graph when its lease ends)",
                    throttle_duration_sec=2.0,
                )
            return
        if self.claim is None:
            self.claim = now
        if now - self.claim < CLAIM_SETTLE_S:
            return
        self.destroy_timer(self.claim_timer)
        self.pub_cmd = self.own(self.create_publisher(Float64MultiArray, c.node_topic(c.COMMANDS), c.data_qos()))
        self.get_logger().info(f"claimed {c.COMMANDS}")
        if self.outputs_matched():
            self.subscribe_inputs()
        else:
            self.wait_timer = self.own(steady_timer(self, 0.05, self.try_subscribe_inputs))

    def after_spin(self, executor, stop):
        if self.claim_failed and self.get_parameter("autostart").value:  # managed: it waits, inactive
            stop.set("command topic not claimed")

    def outputs_matched(self) -> bool:
        """n expected: /effort_controller/commands has n matched readers (the simulator, and a
        recorder when n >= 2), the reference and diagnostics n - 1 (the recorder): the same rule
        as the simulator's. Matched readers (DDS), not graph entries, which come first."""
        n = self.expected
        return (
            self.pub_cmd.get_subscription_count() >= n
            and self.pub_ref.get_subscription_count() >= n - 1
            and self.pub_diag.get_subscription_count() >= n - 1
            and self.pub_cmd_stamped.get_subscription_count() >= n - 1
        )

    def try_subscribe_inputs(self):
        late = time.monotonic() - self.t_created > self.startup_timeout
        if not (self.outputs_matched() or late):
            return
        if late:
            self.get_logger().warn(
                f"outputs not matched to {self.expected} reader(s) within {self.startup_timeout} s (commands "
                f"{self.pub_cmd.get_subscription_count()}, reference {self.pub_ref.get_subscription_count()}); "
                f"subscribing to the inputs anyway"
            )
        self.destroy_timer(self.wait_timer)
        self.wait_timer = None
        self.subscribe_inputs()

    def subscribe_inputs(self):
        # Inputs keep only the newest message: a late controller answers the current state, not a
        # backlog (a queue of stale states made the round trip grow to 15 ms and afntsm diverge).
        qin = c.latest_qos(self.input_depth)
        self.own(self.create_subscription(JointState, c.node_topic(c.JOINT_STATES), self.inputs.on_joint_state, qin))
        if self.needs_pose:
            self.own(self.create_subscription(PoseStamped, c.node_topic(c.EE_POSE), self.inputs.on_pose, qin))
        self.get_logger().info("subscribed to the inputs")

    def publish_config(self):
        params = {k: (list(v) if isinstance(v, (list, tuple, array.array)) else v) for k, v in self.gains.items()}
        self.pub_config.publish(
            c.json_msg(
                {
                    "variant": self.variant,
                    "robot": self.robot,
                    "params": params,
                    "case": self.case,
                    "reading": self.reading,
                    "cumulative": self.cumulative,
                    "joints": list(self.joints),
                    "sync": self.sync,
                    "pose_max_age_s": self.inputs.pose_max_age_ns / 1e9,
                    **self.policy,
                    **self.trajectory_params,
                    "time_origin_ns": self.core.time_origin_ns,
                }
            )
        )

    def on_set_parameters(self, params):
        fixed = [p.name for p in params if p.name in ("variant", "robot")]
        if fixed:  # the law's and the per-joint parameters were declared for them
            return SetParametersResult(
                successful=False,
                reason=f"{', '.join(fixed)} are fixed when the node starts (its parameters follow them)",
            )
        if self.core is None:  # unconfigured: configure validates what is there
            return SetParametersResult(successful=True)
        new = dict(self.gains)
        for prm in params:
            if prm.name in new:
                new[prm.name] = prm.value
        if all(_plain(new[k]) == _plain(v) for k, v in self.gains.items()):
            return SetParametersResult(successful=True)  # no law parameter changes: the law runs on
        try:  # make_law validates every value
            self.core.set_gains(new)
        except Exception as exc:  # never let a bad value take the node down
            return SetParametersResult(successful=False, reason=str(exc))
        self.gains = new
        self.counts["gain_changes"] += 1
        self.get_logger().info(f"gains changed: law rebuilt ({self.counts['gain_changes']} so far)")
        self.publish_config()
        return SetParametersResult(successful=True)

    # -- references from topics (reference:=topic) ----------------------------------
    def refuse_reference(self, what: str, reason: str) -> None:
        self.counts["rejected_references"] += 1
        self.get_logger().warn(f"{what} rejected ({self.counts['rejected_references']} so far): {reason}; holding")

    def reference_problem(self, msg_frame: str) -> str | None:
        """Why no reference can be taken now, or None."""
        if not self.active or self.core.last_t is None:
            return "the controller is not tracking (activate it, and let a state arrive)"
        if msg_frame not in ("", c.FRAME_ID):
            return f"frame {msg_frame!r} is unknown; targets are in {c.FRAME_ID!r} (or '')"
        if self.core.fault is not None:
            return f"protective stop ({self.core.fault})"
        return None

    def on_target(self, msg: PoseStamped) -> None:
        """~/target: a set point, reached by a minimum-jerk path from the current reference within
        max_speed and max_accel, all of it inside the estimated workspace less workspace_margin_m."""
        x1 = [msg.pose.position.x, msg.pose.position.y]
        problem = self.reference_problem(msg.header.frame_id)
        if problem is None and not all(map(math.isfinite, x1)):
            problem = f"the target {x1} is not finite"
        if problem is None:
            problem = workspace_problem(x1, self.core.lhat_now()[:2], self.workspace_margin)
        if problem is None:
            try:
                duration = self.core.follow_target(x1, self.workspace_margin)
            except Exception as exc:  # noqa: BLE001 - a message must never take the node down
                problem = str(exc)
        if problem:
            self.refuse_reference("target", problem)
            return
        self.counts["targets"] += 1
        self.get_logger().info(f"target {x1} m: reached in {duration:.3f} s")

    def on_trajectory(self, msg: MultiDOFJointTrajectory) -> None:
        """~/trajectory: time-stamped points (the first transform of each; velocities and
        accelerations when given), interpolated by quintic splines from the current reference. The
        header stamp is when time_from_start counts from (zero: now). The path followed, blend
        included, must stay inside the estimated workspace and within max_speed and max_accel."""
        problem = self.reference_problem(msg.header.frame_id)
        if problem is None:
            try:
                times, points, velocities, accelerations = trajectory_arrays(
                    msg, self.core.time_origin_ns, self.core.last_t
                )
                problem = trajectory_problem(
                    times, points, self.core.lhat_now()[:2], self.workspace_margin, velocities, accelerations
                )
                if problem is None:
                    end = self.core.follow_trajectory(times, points, velocities, accelerations, self.workspace_margin)
            except Exception as exc:  # noqa: BLE001 - a message must never take the node down
                problem = str(exc)
        if problem:
            self.refuse_reference("trajectory", problem)
            return
        self.counts["trajectories"] += 1
        self.get_logger().info(f"trajectory of {len(msg.points)} points, to t = {end:.3f} s")

    def bad(self, exc):
        """Reject a message: count, log (throttled), answer with the safe command; past
        hold_max_periods in a row, a protective stop. Nothing is answered during a stop, or while
        inactive (it commands nothing then)."""
        self.counts["bad_input"] += 1
        self.get_logger().warn(f"rejected input ({self.counts['bad_input']} so far): {exc}", throttle_duration_sec=1.0)
        if not self.active:
            return
        if self.core.fault is not None:
            return
        fault = self.core.reject(str(exc))
        if fault is not None:
            self.start_protective_stop(fault)
        else:
            self.publish_safe()

    def unmatched(self, ns):
        """A state dropped unanswered: no /ee_pose of its stamp came (sync exact)."""
        self.counts["unmatched"] += 1
        self.get_logger().warn(
            f"no {c.EE_POSE} stamped like the state of {ns} ns ({self.counts['unmatched']} "
            f"states so far): a tracker stamping on its own clock needs sync:=latest",
            throttle_duration_sec=1.0,
        )

    def publish_safe(self):
        self.counts["safe_commands"] += 1
        self.pub_cmd.publish(c.command_msg(self.core.safe_command(), self.msg_cmd))

    def watchdog(self):
        if not self.active or self.last_state_wall is None:
            return
        if time.monotonic() - self.last_state_wall < self.state_timeout:
            return
        if self.run_ended:  # the simulator said its run is over: no state is expected
            return
        if self.core.fault is None:
            self.counts["watchdog"] += 1
            self.start_protective_stop(f"no fresh state for {self.state_timeout} s (state_timeout_s)")

    def check_ownership(self):
        """A second command or state publisher: a protective stop at once, naming the nodes.
        When a name was not known yet (discovery), it is logged once it is, even after the other
        publisher has left the graph. During a protective stop of another cause (a rogue's
        commands or states can stop the controller before discovery shows the rogue), a second
        publisher is still named in the log."""
        if self.pub_cmd is None:
            return
        if self.core.fault is None or self.ownership_fault is None:
            found = conflict(self, self.owned_topics)
            if not found:
                return
            self.ownership_fault = found
            if self.core.fault is None:
                self.start_protective_stop(problem_text(*found))
            else:
                self.get_logger().error(f"during the protective stop ({self.core.fault}): {problem_text(*found)}")
        elif any(UNNAMED in name for name in self.ownership_fault[1]):
            topic, names = self.ownership_fault
            now = named(self, topic, names)
            if now != names:
                self.ownership_fault = (topic, now)
                if not any(UNNAMED in name for name in now):
                    self.get_logger().error(f"the publishers, named: {problem_text(topic, now)}")

    def take_reported_ownership_fault(self, owned) -> None:
        """The simulator ended its run on a second publisher of a topic this node depends on (its
        final status's `ownership`: topic and nodes): a protective stop naming them, as this
        node's own check takes. The simulator may see the second publisher first and leave the
        graph before this node's discovery shows it (a rogue of /joint_states), so its report
        is what tells this node."""
        if self.core is None or not (isinstance(owned, dict) and owned.get("topic") in self.owned_topics):
            return
        nodes = owned.get("nodes")
        if not (isinstance(nodes, list) and len(nodes) > 1):
            return
        found = (owned["topic"], sorted(str(n) for n in nodes))
        text = f"{problem_text(*found)} (the simulator's report)"
        if self.ownership_fault is None:
            self.ownership_fault = found
        if self.core.fault is None:
            self.start_protective_stop(text)
        else:
            self.get_logger().error(f"during the protective stop ({self.core.fault}): {text}")

    # -- protective stop and reset ----------------------------------------------
    def start_protective_stop(self, reason):
        """The torque being applied ramps to zero over safe_ramp_s at the control rate, then
        nothing is published (the driver's command timeout fires) until ~/reset."""
        reason = self.core.protective_stop(reason)
        if self.fault_reported:
            return
        self.fault_reported = True
        self.counts["faults"] += 1
        self.get_logger().error(
            f"protective stop: {reason}; torque ramps to zero over "
            f"{self.core.safety['safe_ramp_s']} s, then no command until "
            f"{self.get_fully_qualified_name()}/reset"
        )
        self.publish_health()
        self.start_ramp()

    def start_ramp(self):
        """Command core.stop_command() at the control rate: the torque ramps to zero, then stops."""
        if self.stop_timer is None:
            self.ramp_step()
            self.stop_timer = steady_timer(self, float(self.gains["period"]), self.ramp_step)

    def cancel_ramp(self):
        if self.stop_timer is not None:
            self.destroy_timer(self.stop_timer)
            self.stop_timer = None

    def ramp_step(self):
        tau = None if self.pub_cmd is None else self.core.stop_command(time.monotonic())
        if tau is None:
            if self.stop_timer is not None:
                self.stop_timer.cancel()
            return
        self.pub_cmd.publish(c.command_msg(tau, self.msg_cmd))

    def on_reset(self, request, response):
        problem = ownership_problem(self, self.owned_topics) if self.core.fault is not None else None
        if problem:
            response.success, response.message = False, f"not re-armed: {problem}"
            self.get_logger().error(response.message)
            return response
        if self.core.reset():
            self.cancel_ramp()
            self.fault_reported = False
            self.ownership_fault = None
            self.last_state_wall = None
            self.get_logger().warn("reset: re-armed; the next state restarts the law")
            self.publish_health()
            response.success, response.message = True, "re-armed"
        else:
            response.success, response.message = False, "not stopped: nothing to reset"
        return response

    def publish_health(self):
        """/diagnostics: OK or the fault, and the counters (on each change of state, every second,
        and at the run's end, so that a bag holds them)."""
        fault = None if self.core is None else self.core.fault
        self.pub_health.publish(
            self.health.msg(
                self.get_clock().now().to_msg(),
                self.counts,
                fault=None if fault is None else f"protective stop: {fault}",
                state=self._state(),
                first={"protective_stop": "false" if fault is None else "true"},
            )
        )

    def _state(self) -> str:
        if self.stopped_by is not None:
            return f"stopped ({self.stopped_by})"
        if self.core is None:
            return "unconfigured"
        if not self.active:
            return "inactive"
        return "run ended" if self.run_ended else "running"

    def on_sim_status(self, msg):
        """A simulator announces each run with a run id: a new id lets the next state be stamped
        before the last one (a new run) instead of faulting. The final status of that run
        (its id and counts, contract.final_status_problem) ends it: the states stop, and the
        watchdog takes that for no fault."""
        try:
            doc = c.json_doc(msg.data)
        except ValueError:
            return
        run_id = doc.get("run_id")
        if doc.get("state") in c.FINAL_STATES and self.run_id is not None:
            if c.final_status_problem(doc, self.run_id) is None and not self.run_ended:
                self.run_ended = True
                self.get_logger().info(f"simulator run {run_id} {doc['state']}: no more states expected")
                self.take_reported_ownership_fault(doc.get("ownership"))
                self.publish_health()
            return
        if doc.get("state") != "running" or not isinstance(run_id, str):
            return
        if self.run_id is not None and run_id != self.run_id:
            self.core.announce_new_run()
            self.get_logger().info(f"new simulator run {run_id}: its first state may go back in time")
        self.run_id, self.run_ended = run_id, False

    def compute(self, stamp, theta, dtheta, effort, xy, pose_ns):
        t0 = time.perf_counter()
        self.last_state_wall = time.monotonic()
        if not self.active:  # inactive: states come, no command goes
            self.counts["ignored_inactive"] += 1
            self.last_inactive_state = (time.monotonic(), (stamp, theta, dtheta, effort, xy, pose_ns))
            return
        step = self.core.update(c.stamp_to_ns(stamp), theta, dtheta, effort, xy, pose_ns)
        if step.fault:
            self.start_protective_stop(step.fault)
            return
        if self.core.fault is not None:  # stopped: the state is not answered
            self.counts["ignored_stopped"] += 1
            return
        if step.approach_s:
            self.get_logger().info(
                f"tracking starts at t = {step.t:.3f} s away from its reference: "
                f"a {step.approach_s:.3f} s approach first"
            )
        if step.restarted:
            self.counts["restarts"] += 1
            self.get_logger().info(f"{step.restarted}: law restarted")
        if step.went_back:
            self.inputs.forget_unmatched(c.stamp_to_ns(stamp))
        if step.origin_changed:
            self.publish_config()  # with the time origin, for offline replay
            if self.core.time_origin_ns:
                self.get_logger().info(f"trajectory time from the state stamped {self.core.time_origin_ns} ns")
        if step.torque_source:
            if self.core.torque_fallback:
                self.counts["torque_fallbacks"] += 1
                self.get_logger().warn(step.torque_source)
            else:
                self.get_logger().info(step.torque_source)
        if step.rejected:  # e.g. a stamp equal to the last one
            self.bad(ValueError(step.rejected))
            return
        if step.clamped:
            self.counts["clamped"] += 1
        if step.rate_limited:
            self.counts["rate_limited"] += 1
        tau = step.tau
        dt_us = (time.perf_counter() - t0) * 1e6
        self.counts["updates"] += 1
        # Reference and diagnostics before the command: the command releases the simulator, whose
        # final status ends the recording, so everything about a state is out before its command.
        ref = c.pose_msg(0, 1, self.core.reference[: self.core.task_size], self.msg_ref)
        ref.header.stamp.sec, ref.header.stamp.nanosec = stamp.sec, stamp.nanosec  # values, not the object
        self.pub_ref.publish(ref)
        if self.counts["updates"] % self.diag_every == 1 % self.diag_every:
            values = self.core.internal_values(self.diag_index)
            values.append(dt_us)
            self.pub_diag.publish(c.diagnostics_msg(stamp, self.diag_names, values, self.msg_diag))
            self.counts["diagnostics"] += 1
        self.pub_cmd_stamped.publish(c.command_stamped_msg(stamp, self.joints, tau, self.msg_cmd_stamped))
        self.pub_cmd.publish(c.command_msg(tau, self.msg_cmd))

    # -- the hooks of node_runner.run_nodes ------------------------------------
    drain_s = 0.2  # after the stop, let the last report go out

    def before_shutdown(self, reason):
        """The last /diagnostics report carries the final counters, for a reader of the topic."""
        self.stopped_by = reason
        self.publish_health()
        self.get_logger().info(f"stopping ({reason}): {self.counts}")


def make_node():
    """The controller node, with the parameters given to rclpy.init: for `main`, and for
    tde_bringup.container, which runs it beside other nodes in one process."""
    return Controller()


def _plain(value):
    """A parameter value comparable with ==: arrays as lists of their values."""
    return list(value) if isinstance(value, (list, tuple, array.array)) else value


def main(args=None):
    apply_ros_defaults()
    from tde_msgs_bridge.node_runner import run_nodes

    return run_nodes([("controller", make_node)], args)


if __name__ == "__main__":
    sys.exit(main())

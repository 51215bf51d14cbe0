"""Drive a managed node through lifecycle transitions while recording what the graph carries, and
print it as JSON.

    python lifecycle_probe.py NODE STEP [STEP ...]

A STEP is a transition (configure, activate, deactivate, cleanup) asked through NODE/change_state,
or `wait:S` (S seconds), or `flowing` (wait, up to 30 s, until /joint_states reaches the probe:
discovery can take a second or more, and a window of states measured before it would be short).
The output, as JSON:
- "steps": [[name, wall time it was asked (or began), ok, wall time it was done]];
- "states": [wall times of /joint_states];
- "commands": [[wall time, tau...]] of effort_controller/commands;
- "stamped": [[stamp ns, tau...]] of tde/command_stamped (the state each answers).
"""

import json
import sys
import time

from tde_msgs_bridge.ros_env import apply_ros_defaults

apply_ros_defaults()

import rclpy  # noqa: E402
from lifecycle_msgs.msg import Transition  # noqa: E402
from lifecycle_msgs.srv import ChangeState  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from tde_msgs_bridge import contract as c  # noqa: E402

TRANSITIONS = {
    "configure": Transition.TRANSITION_CONFIGURE,
    "activate": Transition.TRANSITION_ACTIVATE,
    "deactivate": Transition.TRANSITION_DEACTIVATE,
    "cleanup": Transition.TRANSITION_CLEANUP,
}


def main() -> int:
    node_name, steps = sys.argv[1], sys.argv[2:]
    rclpy.init()
    probe = rclpy.create_node("lifecycle_probe")
    out = {"steps": [], "states": [], "commands": [], "stamped": []}
    q = c.lossless_qos()
    probe.create_subscription(JointState, c.JOINT_STATES, lambda m: out["states"].append(time.time()), q)
    probe.create_subscription(
        Float64MultiArray, c.COMMANDS, lambda m: out["commands"].append([time.time(), *m.data]), q
    )
    probe.create_subscription(
        JointState, c.COMMAND_STAMPED, lambda m: out["stamped"].append([c.stamp_to_ns(m.header.stamp), *m.effort]), q
    )
    client = probe.create_client(ChangeState, f"{node_name}/change_state")
    if not client.wait_for_service(timeout_sec=30.0):
        raise SystemExit(f"no service {node_name}/change_state")

    def spin_for(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(probe, timeout_sec=0.01)

    for step in steps:
        if step == "flowing":
            began, end = time.time(), time.monotonic() + 30.0
            while not out["states"] and time.monotonic() < end:
                rclpy.spin_once(probe, timeout_sec=0.01)
            if not out["states"]:
                raise SystemExit(f"no {c.JOINT_STATES} within 30 s")
            out["steps"].append([step, began, True, time.time()])
            continue
        if step.startswith("wait:"):
            out["steps"].append([step, time.time(), True, time.time()])
            spin_for(float(step[5:]))
            continue
        asked = time.time()
        future = client.call_async(ChangeState.Request(transition=Transition(id=TRANSITIONS[step])))
        rclpy.spin_until_future_complete(probe, future, timeout_sec=30.0)
        out["steps"].append([step, asked, bool(future.result() and future.result().success), time.time()])
    spin_for(0.2)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Listen to the controller's reports on /diagnostics (contract.HEALTH, status QoS) until SIGINT or
SIGTERM, then print, as one JSON line, the last one's counters: {"reports": how many came,
"message": its state or fault, "protective_stop": "true" or "false", "counts": {name: value}}
(tests/ros_helpers.py ControllerCounts). Prints "listening" once subscribed; after the signal it
spins 0.5 s more, for a report still on its way.

    python controller_counts.py
"""

import json
import signal
import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.signals import SignalHandlerOptions

    from tde_msgs_bridge import contract as c

    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda num, _frame: stop.append(num))
    last = {"reports": 0, "message": None, "protective_stop": None, "counts": {}}

    def on_report(msg):
        for st in msg.status:
            if st.hardware_id == c.CONTROLLER_HARDWARE_ID:
                values = {kv.key: kv.value for kv in st.values}
                last.update(message=st.message, protective_stop=values.get("protective_stop"))
                last["counts"] = c.health_counts(msg)
                last["reports"] += 1

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("controller_counts")
    node.create_subscription(DiagnosticArray, c.HEALTH, on_report, c.status_qos())
    print("listening", flush=True)
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.05)
    drain = time.monotonic() + 0.5
    while time.monotonic() < drain:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps(last), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()

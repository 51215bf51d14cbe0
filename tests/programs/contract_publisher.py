"""Publish N joint states and N commands of the contract at ~1 kHz once the recorder subscribed
(tests/test_recorder.py), then stay until the recorder has left /sim/status (30 s at most).
Prints "publishing" before the first and "rate R Hz" after the last.

Flags: "status" sends a final /sim/status at the end (state finished, with the counts);
"early" publishes the first EARLY pairs before any reader is there, then prints "early";
"spoof" gives the run an id, sends a "running" status first and, half-way, two final statuses
from another node ("spoofer"): one without counts, one of another run; "overcount" makes the final
status count LOST commands more than were sent.

    python contract_publisher.py N [status] [spoof] [early] [overcount]
"""

import sys
import time

EARLY = 300
LOST = 5


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy

    from tde_msgs_bridge import contract as c

    n, send_status, spoof = int(sys.argv[1]), "status" in sys.argv[2:], "spoof" in sys.argv[2:]
    run = {"run_id": "run-1"} if spoof else {}
    rclpy.init()
    node = rclpy.create_node("test_publisher")
    rogue = rclpy.create_node("spoofer")
    fake = rogue.create_publisher(c.msg_class(c.TOPIC_TYPES[c.SIM_STATUS]), c.SIM_STATUS, c.status_qos())
    js = node.create_publisher(c.msg_class(c.TOPIC_TYPES[c.JOINT_STATES]), c.JOINT_STATES, c.data_qos())
    cmd = node.create_publisher(c.msg_class(c.TOPIC_TYPES[c.COMMANDS]), c.COMMANDS, c.data_qos())
    st = node.create_publisher(c.msg_class(c.TOPIC_TYPES[c.SIM_STATUS]), c.SIM_STATUS, c.status_qos())

    def publish(k):
        js.publish(c.joint_state_msg(k, 1_000_000, [k, -k], [0.5 * k, 0.0], [0.0, 1.0]))
        cmd.publish(c.command_msg([k, k + 0.25]))

    first = EARLY if "early" in sys.argv[2:] else 0
    for k in range(first):
        publish(k)
    if first:
        print("early", flush=True)
    deadline = time.monotonic() + 20
    while min(p.get_subscription_count() for p in (js, cmd, st)) < 1:
        if time.monotonic() > deadline:
            raise SystemExit("recorder never subscribed")
        time.sleep(0.01)
    print("publishing", flush=True)
    if spoof:
        st.publish(c.status_msg("running", steps=n, **run))
    t0 = time.monotonic()
    for k in range(first, n):
        time.sleep(max(0.0, t0 + (k - first) * 1e-3 - time.monotonic()))
        if spoof and k == n // 2:
            fake.publish(c.status_msg("finished", published={}))
            fake.publish(c.status_msg("finished", run_id="run-2", published={c.JOINT_STATES: k}))
        publish(k)
    print(f"rate {(n - first) / (time.monotonic() - t0):.0f} Hz", flush=True)
    if send_status:
        lost = LOST if "overcount" in sys.argv[2:] else 0
        st.publish(c.status_msg("finished", published={c.JOINT_STATES: n, c.COMMANDS: n + lost}, **run))
    deadline = time.monotonic() + 30
    while st.get_subscription_count() > 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()

"""tde-lifecycle: ask a managed (lifecycle) node for its state or a transition, through its
standard lifecycle services (`<node>/get_state`, `<node>/change_state`), as `ros2 lifecycle`
does on a full install:

    tde-lifecycle /controller get            ros2 lifecycle get /controller
    tde-lifecycle /controller configure      ros2 lifecycle set /controller configure
    tde-lifecycle /controller activate       ros2 lifecycle set /controller activate
    tde-lifecycle /controller deactivate     ros2 lifecycle set /controller deactivate
    tde-lifecycle /controller cleanup        ros2 lifecycle set /controller cleanup
    tde-lifecycle /controller shutdown       ros2 lifecycle set /controller shutdown

It prints the node's state after the request (`inactive [2]`) and exits 0, or 1 when the node
refused the transition (its log says why), or 2 when the node did not answer or the request is
malformed.
"""

from __future__ import annotations

import argparse
import sys

from tde_msgs_bridge.ros_env import apply_ros_defaults, domain_id_problem

# the transitions a user asks for, by the names `ros2 lifecycle set` takes (lifecycle_msgs/Transition)
TRANSITIONS = ("configure", "activate", "deactivate", "cleanup", "shutdown")
COMMANDS = ("get",) + TRANSITIONS


def _call(node, client, request, timeout_s: float):
    import rclpy

    if not client.wait_for_service(timeout_sec=timeout_s):
        raise TimeoutError(f"no service {client.srv_name} within {timeout_s:g} s: is the node running, and managed?")
    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout_s)
    if future.result() is None:
        raise TimeoutError(f"{client.srv_name} did not answer within {timeout_s:g} s")
    return future.result()


def transition_id(name: str) -> int:
    """The lifecycle_msgs/Transition id of a transition asked for by name (ValueError if unknown)."""
    from lifecycle_msgs.msg import Transition

    ids = {
        "configure": Transition.TRANSITION_CONFIGURE,
        "activate": Transition.TRANSITION_ACTIVATE,
        "deactivate": Transition.TRANSITION_DEACTIVATE,
        "cleanup": Transition.TRANSITION_CLEANUP,
    }
    if name in ids:
        return ids[name]
    raise ValueError(f"unknown transition {name!r}; valid: {', '.join(TRANSITIONS)}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tde-lifecycle", description=__doc__.split("\n\n")[0])
    ap.add_argument("node", help="the managed node's name, e.g. /controller or /arm1/controller")
    ap.add_argument("command", choices=COMMANDS)
    ap.add_argument("--timeout", type=float, default=10.0, help="the longest wait for the node [s]")
    args = ap.parse_args(argv)
    apply_ros_defaults()
    problem = domain_id_problem()
    if problem:
        ap.error(problem)
    node_name = args.node if args.node.startswith("/") else "/" + args.node
    import rclpy
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState, GetAvailableTransitions, GetState

    rclpy.init()
    probe = rclpy.create_node("tde_lifecycle_client")
    try:
        if args.command in TRANSITIONS:
            if args.command == "shutdown":  # from whichever state the node is in
                avail = _call(
                    probe,
                    probe.create_client(GetAvailableTransitions, f"{node_name}/get_available_transitions"),
                    GetAvailableTransitions.Request(),
                    args.timeout,
                )
                labels = {t.transition.label: t.transition.id for t in avail.available_transitions}
                tid = next((i for label, i in labels.items() if label.startswith("shutdown")), None)
                if tid is None:
                    print(f"tde-lifecycle: {node_name} offers no shutdown now ({', '.join(labels)})", file=sys.stderr)
                    return 1
            else:
                tid = transition_id(args.command)
            request = ChangeState.Request(transition=Transition(id=tid))
            done = _call(probe, probe.create_client(ChangeState, f"{node_name}/change_state"), request, args.timeout)
            if not done.success:
                print(f"tde-lifecycle: {node_name} refused {args.command} (its log says why)", file=sys.stderr)
        else:
            done = None
        state = _call(probe, probe.create_client(GetState, f"{node_name}/get_state"), GetState.Request(), args.timeout)
        print(f"{state.current_state.label} [{state.current_state.id}]")
        return 1 if done is not None and not done.success else 0
    except TimeoutError as exc:
        print(f"tde-lifecycle: {exc}", file=sys.stderr)
        return 2
    finally:
        probe.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    raise SystemExit(main())

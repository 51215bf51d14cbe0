"""How every node of the project starts, spins and stops.

- rclpy.init with our own SIGINT/SIGTERM handlers that only set a flag, so a
  node always leaves its loop and cleans up (closes its bag, logs its counts).
- EventsExecutor driven by spin_once(timeout): here its spin() busy-loops at
  100 % CPU and does not return on shutdown (measured with the PyPI wheels).
Call `apply_ros_defaults()` before importing this module's users' rclpy.
"""
from __future__ import annotations

import signal
import sys
import time
from typing import Callable, Optional


class StopFlag:
    def __init__(self):
        self.reason: Optional[str] = None

    def set(self, reason: str) -> None:
        if self.reason is None:
            self.reason = reason

    def __bool__(self) -> bool:
        return self.reason is not None


def init_ros(args=None) -> StopFlag:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopFlag()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda num, _frame: stop.set(signal.Signals(num).name))
    return stop


def start_node(label: str, factory, args=None):
    """init_ros, build the node, attach an executor: (node, executor, stop), or None after printing
    why the node could not be built (invalid parameter values or types); the caller exits 2."""
    import rclpy

    stop = init_ros(args)
    try:
        node = factory()
    except Exception as exc:  # rclpy's parameter-type errors are not ValueErrors
        print(f"{label}: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return None
    return node, make_executor(node), stop


def make_executor(node):
    from rclpy.experimental import EventsExecutor

    executor = EventsExecutor()
    executor.add_node(node)
    return executor


def spin_until(executor, stop: StopFlag, check: Optional[Callable[[], None]] = None, timeout_sec: float = 0.05):
    """spin_once until `stop` is set (by a signal, or by `check`, called after every spin) or the
    context is shut down (checked every 20 ms, so noticed within timeout_sec + 20 ms)."""
    import rclpy

    # rclpy.ok() takes a lock; at 1 kHz and several messages a step, asking it after every event
    # cost a recorder ~10 % of its CPU. Ask it every 20 ms (our signal handlers set `stop`).
    context, next_ok = rclpy.get_default_context(), 0.0
    while not stop:
        now = time.monotonic()
        if now >= next_ok:
            if not context.ok():
                break
            next_ok = now + 0.02
        executor.spin_once(timeout_sec=timeout_sec)
        if check is not None:
            check()


def hold_cpu_latency(node, name: str = "cpu_latency_us"):
    """Declare the parameter `name`: -1 (the default) leaves the CPUs' idle states to the system;
    an integer >= 0 asks for that wake-up latency bound, in microseconds, while the process runs
    (a PM QoS request, see cpu_latency). Returns the request or None. A value below -1 raises
    ValueError; a request that cannot be held is logged as a warning and the node runs on."""
    from .cpu_latency import latency_setting, request_cpu_latency

    value = latency_setting(node.declare_parameter(name, -1).value, name)
    if value is None:
        return None
    request, message = request_cpu_latency(value)
    (node.get_logger().info if request is not None else node.get_logger().warning)(message)
    return request


def shutdown(executor, node, ack_timeout_s: float = 2.0) -> None:
    """Stop cleanly. Reliable messages still unacknowledged by a live reader would be lost with
    the writer, so first wait (bounded, across all publishers) until they are acknowledged."""
    import rclpy
    from rclpy.duration import Duration

    deadline = time.monotonic() + ack_timeout_s
    for pub in list(node.publishers):
        left = deadline - time.monotonic()
        if left <= 0:
            break
        try:
            pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        except Exception:  # a publisher already gone: nothing to wait for
            pass
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()

"""How every node of the project starts, spins and stops.

- rclpy.init with our own SIGINT/SIGTERM handlers that only set a flag, so a
  node always leaves its loop and cleans up (closes its bag, logs its counts);
  from its teardown on, SIGINT is ignored (a second Ctrl-C cannot kill it while it exits)
  and SIGTERM has its default action (it ends the process at once).
- The teardown is bounded (TEARDOWN_LIMIT_S, then BACKSTOP_S), and the process then ends
  without the interpreter's finalization (end_process), where the C++ destructors of rclpy's and
  Fast DDS's objects run with the GIL held: about 1 s of every exit, and a deadlock there is
  beyond any signal handler or guard.
- EventsExecutor driven in chunks (spin_until): with the PyPI wheels its spin()
  busy-loops at 100 % CPU and does not return on shutdown.
- The free space of the ROS log directory is watched (log_space): a full disk is said on stderr.
- `run_nodes`: one or more nodes in one process on one executor, the way each
  node's own executable runs it and the way the `container` executable runs
  several (composition, as rclcpp_components' component_container does).
  A node may define these hooks; all are optional:
    after_spin(executor, stop)  called every 20 ms of spinning; may set `stop` (the run ended)
                                or run a loop of its own on the executor (real time)
    before_shutdown(reason)     once `stop` is set, before the drain (also after an exception
                                out of the spin, which fails the process: exit code >= 1)
    drain_s                     seconds to keep spinning after that (final messages out)
    before_teardown()           after the drain, before the DDS teardown: close what the node
                                writes (a bag) and settle `exit_code`; the teardown may hang, and
                                the guard then ends the process with the code read after this
    exit_code                   the process's exit code as far as this node goes (0)
    cpu_latency                 a request of `hold_cpu_latency`, released after the node is destroyed
Call `apply_ros_defaults()` before importing this module's users' rclpy.
"""

from __future__ import annotations

import faulthandler
import logging
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable
from typing import NoReturn


class StopFlag:
    def __init__(self):
        self.reason: str | None = None

    def set(self, reason: str) -> None:
        if self.reason is None:
            self.reason = reason

    def __bool__(self) -> bool:
        return self.reason is not None


def steady_timer(node, period_s: float, callback):
    """A timer of `node` on the steady (monotonic) clock: it runs whatever `use_sim_time` says, so
    start-up waits and watchdogs work before, and without, any /clock."""
    from rclpy.clock import Clock, ClockType

    return node.create_timer(period_s, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


def init_ros(args=None) -> StopFlag:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopFlag()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda num, _frame: stop.set(signal.Signals(num).name))
    return stop


def make_executor(*nodes):
    from rclpy.experimental import EventsExecutor

    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    return executor


def run_nodes(builders, args=None) -> int:
    """Build the nodes of `builders`, [(label, factory)], in order, spin them on one executor until
    a signal or a node's `after_spin` sets the stop flag, then shut all down (see the hooks above).
    The exit code is 2 when ROS_DOMAIN_ID is out of range, the arguments or a parameters file are
    malformed, a node could not be built (its label and why are printed, the nodes already built
    are destroyed) or a parameter given is one no node declares; else the highest of the nodes'
    `exit_code`s. It is returned while rclpy has not started; once it has, the process ends with it
    (end_process): this runs a process's nodes, as its `main`."""
    import rclpy

    from .ros_env import domain_id_problem

    problem = domain_id_problem()
    if problem:
        print(problem, file=sys.stderr)
        return 2
    try:
        stop = init_ros(args)
    except Exception as exc:  # rclpy's RCLError: a malformed --ros-args or parameters file
        print(f"invalid ROS arguments or parameters file: {str(exc).strip()}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    nodes, problem = [], None
    for label, factory in builders:
        try:
            nodes.append(factory())
        except Exception as exc:  # rclpy's parameter-type errors are not ValueErrors
            problem = f"{label}: {exc}"
            break
    problem = problem or unknown_overrides(nodes)
    if problem is None:
        end_process(_spin(nodes, stop))
    print(problem, file=sys.stderr)
    guard = _teardown_guard(2)
    for node in nodes:
        node.destroy_node()
        _release(node)
    rclpy.try_shutdown()
    guard.cancel()
    end_process(2)


def end_process(code: int) -> NoReturn:
    """End the process with `code` once its nodes are destroyed and rclpy is shut down (its log
    files closed), after Python's logging and stdout/stderr are flushed, without the interpreter's
    finalization. That finalization collects what is left of rclpy's and Fast DDS's objects and
    runs their C++ destructors with the GIL held, where no signal handler and no guard thread can
    run: it takes about 1 s of a node's exit, and a deadlock there keeps a process whose run is
    over alive until SIGKILL. Nothing the project writes waits for it: a bag is closed in its
    node's teardown, before this."""
    logging.shutdown()
    _flush_output()
    os._exit(code)


def _flush_output() -> None:
    """Flush stdout and stderr before an exit that flushes nothing (os._exit, _exit)."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # closed, or a full disk: the code still goes out
            pass


def unknown_overrides(nodes) -> str | None:
    """What is wrong when a parameter given to the process (-p, a parameters file) is one no node
    of it declares (a misspelt `efort_limit` would otherwise be ignored): its name and the closest
    valid ones; None when every override is used."""
    import difflib

    declared = set()
    for node in nodes:
        declared |= set(node._parameters)
    lines = []
    for node in nodes:
        for name in sorted(set(node._parameter_overrides) - declared):
            if name.startswith("qos_overrides."):
                continue
            close = difflib.get_close_matches(name, declared, n=3, cutoff=0.6)
            hint = f"; did you mean {' or '.join(close)}?" if close else ""
            lines.append(f"{node.get_name()}: unknown parameter {name!r}{hint} (valid: {', '.join(sorted(declared))})")
    return "\n".join(dict.fromkeys(lines)) or None


def _spin(nodes, stop: StopFlag) -> int:
    from .log_space import LOG_CHECK_S, LogSpaceWatch, ros_log_dir

    executor = make_executor(*nodes)
    log_watch = LogSpaceWatch([ros_log_dir()])  # a full disk must not silence the log unnoticed
    log_watch.check()
    log_timer = steady_timer(nodes[0], LOG_CHECK_S, log_watch.check)
    hooks = [_hook(node, "after_spin") for node in nodes if hasattr(node, "after_spin")]

    def check():
        for hook in hooks:
            if not stop:
                hook(executor, stop)

    failed = False
    try:
        spin_until(executor, stop, check)
    except BaseException:  # a bug in a callback or a hook: printed now, the nodes still stop
        traceback.print_exc()
        failed = True
    failed |= _call_hooks(nodes, "before_shutdown", "an exception (above)" if failed else stop.reason or "shutdown")
    if not failed:
        deadline = time.monotonic() + max([getattr(node, "drain_s", 0.0) for node in nodes])
        try:
            while time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
        except BaseException:
            traceback.print_exc()
            failed = True
    # The stop is under way: SIGINT is ignored from here on. A second Ctrl-C, or a launcher's
    # stop after its own SIGINT, must not kill the process by the signal (exit code -2, lost,
    # nothing logged). SIGTERM ends it at once (its default action: a launcher's next step), even
    # where the teardown is stuck in C++ and no Python handler could run.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    nodes[0].destroy_timer(log_timer)
    # Every result is closed and the exit code settled before the DDS teardown, which may hang:
    # the guard ends the process with the code it is armed with, from wherever it hangs.
    failed |= _call_hooks(nodes, "before_teardown")
    code = max([1 if failed else 0] + [int(getattr(node, "exit_code", 0)) for node in nodes])
    guard = _teardown_guard(code)
    try:
        shutdown(executor, nodes)
    except Exception:
        traceback.print_exc()
        code = max(code, 1)
    finally:
        for node in nodes:
            _release(node)
        guard.cancel()
    return code


def _call_hooks(nodes, name: str, *args) -> bool:
    """Call each node's hook `name` (if it has one), each whatever the others raise: whether one
    raised (printed)."""
    raised = False
    for node in nodes:
        try:
            _hook(node, name)(*args)
        except Exception:
            traceback.print_exc()
            raised = True
    return raised


TEARDOWN_LIMIT_S = 10.0  # the longest a process waits for its DDS teardown once its work is done [s]


BACKSTOP_S = 2.0  # after TEARDOWN_LIMIT_S, when the native backstop ends a process the guard thread could not [s]


class _TeardownGuard:
    def __init__(self, timer, native):
        self.timer, self.native = timer, native

    def cancel(self) -> None:
        self.timer.cancel()
        faulthandler.cancel_dump_traceback_later()
        if self.native is not None:
            self.native.cancel()


def _teardown_guard(code: int) -> _TeardownGuard:
    """A started guard that ends the process with `code` should its teardown (acknowledgments,
    then destroying the nodes' publishers, subscriptions and timers) outlast TEARDOWN_LIMIT_S,
    after printing where each thread was. Every result is out by then (the recorder's bag is
    closed). Fast DDS has been seen to deadlock there: a recorder hung for 30 s after its bag was
    complete, and a controller in `destroy_publisher`, in a run of two graphs at once.
    The guard is a Python thread, which cannot run while C++ code holds the GIL (as rclpy's
    destroy calls do). So BACKSTOP_S / 2 after TEARDOWN_LIMIT_S faulthandler's own native thread
    prints every thread's Python stack ("Timeout (0:00:11)!"), and BACKSTOP_S after it a native
    timer (`_NativeExit`) ends the process with the same code. Where there is no such timer,
    faulthandler ends the process itself, BACKSTOP_S after TEARDOWN_LIMIT_S, with exit code 1."""
    import threading

    def hung():
        print(f"teardown still running after {TEARDOWN_LIMIT_S:g} s: exiting with {code}", file=sys.stderr, flush=True)
        faulthandler.dump_traceback(all_threads=True)
        _flush_output()
        os._exit(code)

    _flush_output()  # what is written by now, before a native exit could cut it off
    timer = threading.Timer(TEARDOWN_LIMIT_S, hung)
    timer.daemon = True
    native = _NativeExit.start(TEARDOWN_LIMIT_S + BACKSTOP_S, code)
    if native is None:
        faulthandler.dump_traceback_later(TEARDOWN_LIMIT_S + BACKSTOP_S, exit=True)
    else:
        faulthandler.dump_traceback_later(TEARDOWN_LIMIT_S + BACKSTOP_S / 2, exit=False)
    timer.start()
    return _TeardownGuard(timer, native)


class _NativeExit:
    """A POSIX timer (timer_create with SIGEV_THREAD) whose thread, started by the C library, calls
    `_exit(code)` once `delay_s` has passed: no Python code and no GIL is involved, so it ends a
    process whose main thread is stuck in C++ with the GIL held. The timer passes its value to the
    function as a `union sigval`, which the 64-bit Linux calling conventions (x86-64, AArch64)
    pass in the register where `_exit` reads its int."""

    CLOCK_MONOTONIC, SIGEV_THREAD = 1, 2

    def __init__(self, libc, timer_id):
        self.libc, self.timer_id = libc, timer_id

    @classmethod
    def start(cls, delay_s: float, code: int):
        """The started timer; None off 64-bit Linux, or where the C library lacks timer_create."""
        import ctypes

        class SigEvent(ctypes.Structure):  # struct sigevent, Linux: 64 bytes
            _fields_ = [
                ("value", ctypes.c_void_p),
                ("signo", ctypes.c_int),
                ("notify", ctypes.c_int),
                ("function", ctypes.c_void_p),
                ("attribute", ctypes.c_void_p),
                ("pad", ctypes.c_int * 8),
            ]

        class TimeSpec(ctypes.Structure):
            _fields_ = [("sec", ctypes.c_long), ("nsec", ctypes.c_long)]

        class ITimerSpec(ctypes.Structure):
            _fields_ = [("interval", TimeSpec), ("value", TimeSpec)]

        if not sys.platform.startswith("linux") or ctypes.sizeof(ctypes.c_void_p) != 8:
            return None
        try:
            libc = ctypes.CDLL(None)
            create, settime = libc.timer_create, libc.timer_settime  # glibc >= 2.34 has them in libc
            exit_fn = ctypes.cast(libc._exit, ctypes.c_void_p).value
        except (AttributeError, OSError):
            return None
        event = SigEvent(value=code & 0xFF, notify=cls.SIGEV_THREAD, function=exit_fn)
        timer_id = ctypes.c_void_p()
        if create(cls.CLOCK_MONOTONIC, ctypes.byref(event), ctypes.byref(timer_id)) != 0:
            return None
        sec = int(delay_s)
        spec = ITimerSpec(value=TimeSpec(sec, int(round((delay_s - sec) * 1e9))))
        if settime(timer_id, 0, ctypes.byref(spec), None) != 0:
            libc.timer_delete(timer_id)
            return None
        return cls(libc, timer_id)

    def cancel(self) -> None:
        self.libc.timer_delete(self.timer_id)


def _hook(node, name):
    return getattr(node, name, None) or (lambda *_: None)


def _release(node) -> None:
    request = getattr(node, "cpu_latency", None)
    if request is not None:
        request.release()


def spin_until(executor, stop: StopFlag, check: Callable[[], None] | None = None, node=None, chunk_s: float = 0.02):
    """Spin until `stop` is set (by a signal, or by `check`) or the context is shut down.

    The executor runs events in its own (native) loop for chunks of `chunk_s`: a steady timer on
    `node` (default: the executor's first node) ends each chunk. Between chunks, `check` is called
    and the context asked whether it is still up, so either is noticed within `chunk_s`. Calling
    spin_once per event instead costs more CPU per event, a tenth of a lock-step step
    (docs/performance.md); and the executor's own timeout does not end a chunk while events keep
    coming, hence the timer."""
    import rclpy
    from rclpy.task import Future

    node = node if node is not None else executor.get_nodes()[0]
    chunk = [Future()]

    def end_chunk():
        if not chunk[0].done():
            chunk[0].set_result(None)

    timer = steady_timer(node, chunk_s, end_chunk)
    context = rclpy.get_default_context()
    try:
        while not stop and context.ok():
            chunk[0] = Future()
            executor.spin_until_future_complete(chunk[0], timeout_sec=2 * chunk_s)
            if check is not None:
                check()
    finally:
        node.destroy_timer(timer)


def _cpu_latency_spec():
    from .cpu_latency import MAX_LATENCY_US
    from .parameters import Spec

    return Spec(
        -1,
        "-1: leave the CPUs' idle states to the system; >= 0: hold their wake-up latency at most this [us] "
        "while the process runs (a PM QoS request)",
        (-1, MAX_LATENCY_US),
    )


CPU_LATENCY_SPEC = _cpu_latency_spec()  # the parameter hold_cpu_latency declares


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


def shutdown(executor, nodes, ack_timeout_s: float = 2.0) -> None:
    """Stop cleanly. Reliable messages still unacknowledged by a live reader would be lost with
    the writer, so first wait (bounded, across all publishers of all `nodes`, a node or a list)
    until they are acknowledged. A reader acknowledges when a heartbeat asks: the project's Fast
    DDS profiles send one every 100 ms (fastdds_profile.xml), so the wait is short."""
    import rclpy
    from rclpy.duration import Duration

    nodes = list(nodes) if isinstance(nodes, (list, tuple)) else [nodes]
    deadline = time.monotonic() + ack_timeout_s
    for pub in [pub for node in nodes for pub in node.publishers]:
        left = deadline - time.monotonic()
        if left <= 0:
            break
        try:
            pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        except Exception:  # a publisher already gone: nothing to wait for
            pass
    executor.shutdown()
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown()

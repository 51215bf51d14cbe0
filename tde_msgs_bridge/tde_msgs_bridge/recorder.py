"""The recorder node: write contract topics, serialized bytes untouched, to a rosbag2 (MCAP) bag.

Stops on SIGINT/SIGTERM, or (stop_on_sim_finished) once /sim/status says "finished"/"error" and
every topic it records has received the "published" count that status reports, or drain_timeout_s
passed. Only the simulator that started the run ends it: a final status must carry the run id of
the first status heard and the message counts (contract.final_status_problem); any other is
logged and ignored, and recording goes on. Always closes the writer, so the bag has its MCAP
summary and metadata.yaml.
"""
import os
import shutil
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from tde_msgs_bridge import contract
from tde_msgs_bridge.node_runner import init_ros, make_executor, shutdown, spin_until
from tde_msgs_bridge.ros_env import apply_ros_defaults, domain_id_problem

MIN_FREE_BYTES = 50 * 1024 * 1024


def check_out(out: Path):
    """Return a reason why ``out`` cannot become a new bag directory, or None."""
    if out.exists():
        return f'output path {out} exists already; pass a new directory as -p out:=...'
    parent = out.parent
    while not parent.exists():
        parent = parent.parent
    if not os.access(parent, os.W_OK | os.X_OK):
        return f'cannot create {out}: directory {parent} is not writable'
    free = shutil.disk_usage(parent).free
    if free < MIN_FREE_BYTES:
        return f'cannot record to {out}: only {free / 1e6:.1f} MB free on {parent} (need 50 MB)'
    return None


def rosbags_qos(profile):
    """rclpy QoSProfile -> rosbags Qos, so metadata.yaml's offered_qos_profiles match the QoS used."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    def t(d):
        return QosTime(d.nanoseconds // 1_000_000_000, d.nanoseconds % 1_000_000_000)

    return Qos(QosHistory[profile.history.name], profile.depth, QosReliability[profile.reliability.name],
               QosDurability[profile.durability.name], t(profile.deadline), t(profile.lifespan),
               QosLiveliness[profile.liveliness.name], t(profile.liveliness_lease_duration),
               profile.avoid_ros_namespace_conventions)


def main(args=None):
    apply_ros_defaults()
    problem = domain_id_problem()
    if problem:
        print(problem, file=sys.stderr)
        return 2
    import rclpy
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    from std_msgs.msg import String

    # SIGINT/SIGTERM set the flag: leave the spin loop, close the bag, exit 0.
    stop = init_ros(args)

    node = rclpy.create_node('recorder')
    log = node.get_logger()
    stamp = datetime.now(timezone.utc).strftime('%Y%m%dT%H%M%SZ')
    out = Path(node.declare_parameter('out', f'bags/{stamp}').value).expanduser().absolute()
    topics = list(node.declare_parameter('topics', list(contract.TOPIC_TYPES)).value)
    stop_on_finished = node.declare_parameter('stop_on_sim_finished', True).value
    drain_timeout_s = node.declare_parameter('drain_timeout_s', 5.0).value

    from rcl_interfaces.msg import SetParametersResult

    node.add_on_set_parameters_callback(lambda params: SetParametersResult(
        successful=False, reason=f"{params[0].name} is fixed once recording has started"))
    unknown = [t for t in topics if t not in contract.TOPIC_TYPES]
    repeated = sorted({t for t in topics if topics.count(t) > 1})
    problem = (check_out(out)
               or (unknown and f'unknown topic(s) {unknown}; known: {list(contract.TOPIC_TYPES)}')
               or (repeated and f'topic(s) {repeated} given more than once in topics')
               or (not drain_timeout_s >= 0.0 and f'drain_timeout_s must be >= 0 s, got {drain_timeout_s}'))
    if problem:
        log.error(f'{problem}')
        node.destroy_node()
        rclpy.try_shutdown()
        return 1

    out.parent.mkdir(parents=True, exist_ok=True)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    counts = {t: 0 for t in topics}
    drain = {'expected': None, 'deadline': None}
    run = {}     # 'id': the run id of the first status heard

    def on_status(data):
        if not stop_on_finished or drain['expected'] is not None:
            return
        try:
            status = contract.json_doc(deserialize_message(data, String).data)
        except ValueError as exc:
            log.warning(f'unreadable /sim/status ({exc})')
            return
        if 'id' not in run:
            run['id'] = status.get('run_id')
            log.info(f'simulator run {run["id"]}')
        if status.get('state') in contract.FINAL_STATES:
            problem = contract.final_status_problem(status, run['id'])
            if problem:
                log.warning(f'ignored a final /sim/status ({status.get("state")}): {problem}')
                return
            published = status['published']
            drain['expected'] = {t: int(n) for t, n in published.items() if t in counts}
            drain['deadline'] = time.monotonic() + drain_timeout_s
            log.info(f'sim {status["state"]}; draining until counts reach {drain["expected"]}')

    def make_callback(topic, conn):
        def on_message(data):
            writer.write(conn, time.time_ns(), data)
            counts[topic] += 1
            if topic == contract.SIM_STATUS:
                on_status(data)
        return on_message

    for topic in topics:
        qos = contract.status_qos() if topic in contract.LATCHED_TOPICS else contract.lossless_qos()
        msgtype = contract.TOPIC_TYPES[topic]
        conn = writer.add_connection(topic, msgtype, typestore=typestore, serialization_format='cdr',
                                     offered_qos_profiles=[rosbags_qos(qos)])
        node.create_subscription(contract.msg_class(msgtype), topic, make_callback(topic, conn), qos, raw=True)
    if stop_on_finished and contract.SIM_STATUS not in counts:  # watch the status without recording it
        node.create_subscription(String, contract.SIM_STATUS, on_status, contract.status_qos(), raw=True)

    executor = make_executor(node)
    log.info(f'recording {len(topics)} topic(s) to {out}')

    def check_drained():
        if drain['expected'] is None:
            return
        short = {t: (counts[t], n) for t, n in drain['expected'].items() if counts[t] < n}
        if not short:
            stop.set('sim finished, all published messages received')
        elif time.monotonic() > drain['deadline']:
            log.warning('drain timeout; short topics (received, published): '
                        + ', '.join(f'{t} ({got}, {n})' for t, (got, n) in short.items()))
            stop.set('sim finished, drain timeout')

    try:
        spin_until(executor, stop, check_drained)
    finally:
        writer.close()
        log.info(f'stopped ({stop.reason or "context shut down"}); counts '
                 + ', '.join(f'{t}={n}' for t, n in counts.items()))
        print(f'bag: {out}', flush=True)
        shutdown(executor, node)
    return 0


if __name__ == '__main__':
    sys.exit(main())

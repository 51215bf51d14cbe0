"""The recorder executable against a publisher in another process; bag.py on good and bad paths."""
import signal
import subprocess
import sys
import time

import pytest
import yaml

from tde_msgs_bridge import contract
from tde_msgs_bridge.bag import bag_info, read_bag

RECORDER = ('ros2_ws', 'install', 'tde_msgs_bridge', 'lib', 'tde_msgs_bridge', 'recorder')
N = 2000

# argv: count, then "status" to send /sim/status finished at the end ("spoof": with a run id, first
# "running", and half-way a final status without counts from another node). Waits until the recorder
# subscribed, prints "publishing", publishes at ~1 kHz, then stays until the recorder has left.
PUBLISHER = r'''
import sys, time
from tde_msgs_bridge.ros_env import apply_ros_defaults
apply_ros_defaults()
import rclpy
from tde_msgs_bridge import contract as c
n, send_status, spoof = int(sys.argv[1]), 'status' in sys.argv[2:], 'spoof' in sys.argv[2:]
run = {'run_id': 'run-1'} if spoof else {}
rclpy.init()
node = rclpy.create_node('test_publisher')
rogue = rclpy.create_node('spoofer')
fake = rogue.create_publisher(c.msg_class(c.TOPIC_TYPES[c.SIM_STATUS]), c.SIM_STATUS, c.status_qos())
js = node.create_publisher(c.msg_class(c.TOPIC_TYPES[c.JOINT_STATES]), c.JOINT_STATES, c.data_qos())
cmd = node.create_publisher(c.msg_class(c.TOPIC_TYPES[c.COMMANDS]), c.COMMANDS, c.data_qos())
st = node.create_publisher(c.msg_class(c.TOPIC_TYPES[c.SIM_STATUS]), c.SIM_STATUS, c.status_qos())
deadline = time.monotonic() + 20
while min(p.get_subscription_count() for p in (js, cmd, st)) < 1:
    assert time.monotonic() < deadline, 'recorder never subscribed'
    time.sleep(0.01)
print('publishing', flush=True)
if spoof:
    st.publish(c.status_msg('running', steps=n, **run))
t0 = time.monotonic()
for k in range(n):
    time.sleep(max(0.0, t0 + k * 1e-3 - time.monotonic()))
    if spoof and k == n // 2:
        fake.publish(c.status_msg('finished', published={}))
        fake.publish(c.status_msg('finished', run_id='run-2', published={c.JOINT_STATES: k}))
    js.publish(c.joint_state_msg(k, 1_000_000, [k, -k], [0.5 * k, 0.0], [0.0, 1.0]))
    cmd.publish(c.command_msg([k, k + 0.25]))
print(f'rate {n / (time.monotonic() - t0):.0f} Hz', flush=True)
if send_status:
    st.publish(c.status_msg('finished', published={c.JOINT_STATES: n, c.COMMANDS: n}, **run))
deadline = time.monotonic() + 30
while st.get_subscription_count() > 0 and time.monotonic() < deadline:
    time.sleep(0.05)
node.destroy_node()
rclpy.shutdown()
'''


def _start(repo_root, env, tmp_path, *params):
    cmd = [str(repo_root.joinpath(*RECORDER)), '--ros-args']
    for p in params:
        cmd += ['-p', p]
    return subprocess.Popen(cmd, env=env, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _publisher(env, n, *flags):
    return subprocess.Popen([sys.executable, '-c', PUBLISHER, str(n), *flags], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _bag_line(stdout):
    lines = [ln for ln in stdout.splitlines() if ln.startswith('bag: ')]
    assert len(lines) == 1, stdout
    return lines[0][len('bag: '):]


def _check_content(msgs, n_expected=None):
    js, cmd = msgs[contract.JOINT_STATES], msgs[contract.COMMANDS]
    if n_expected is not None:
        assert len(js) == len(cmd) == n_expected
    for k, (_, m) in enumerate(js):
        assert list(m.position) == [k, -k] and list(m.name) == list(contract.JOINT_NAMES)
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == contract.stamp_of_step(k, 1_000_000)
    for k, (_, m) in enumerate(cmd):
        assert list(m.data) == [k, k + 0.25]
    for series in (js, cmd):
        times = [t for t, _ in series]
        assert times == sorted(times)


def test_records_everything_and_stops_on_sim_finished(repo_root, ros_env, tmp_path):
    env = ros_env(171)
    out = tmp_path / 'run1'
    t0 = time.monotonic()
    rec = _start(repo_root, env, tmp_path, f'out:={out}')
    pub = _publisher(env, N, 'status')
    try:
        rec_out, rec_err = rec.communicate(timeout=30)
        pub_out, pub_err = pub.communicate(timeout=10)
    finally:
        rec.kill(), pub.kill()
    elapsed = time.monotonic() - t0
    assert rec.returncode == 0, rec_err
    assert pub.returncode == 0, pub_err
    assert _bag_line(rec_out) == str(out)
    print(f'recorder run {elapsed:.1f} s; publisher {pub_out.split()[-2:]}')

    meta = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert len(list(out.glob('*.mcap'))) == 1
    for entry in meta['topics_with_message_count']:
        qos = entry['topic_metadata']['offered_qos_profiles']
        assert qos, entry
        name = entry['topic_metadata']['name']
        assert qos[0]['reliability'] == 'reliable'
        assert qos[0]['durability'] == ('transient_local' if name in contract.LATCHED_TOPICS else 'volatile')

    msgs = read_bag(out)
    _check_content(msgs, N)
    assert len(msgs[contract.SIM_STATUS]) == 1
    assert '"finished"' in msgs[contract.SIM_STATUS][0][1].data
    info = bag_info(out)
    assert info['topics'][contract.JOINT_STATES] == {'type': 'sensor_msgs/msg/JointState', 'count': N}
    assert info['topics'][contract.COMMANDS]['count'] == N
    assert info['topics'][contract.CLOCK]['count'] == 0


@pytest.mark.parametrize('sig, domain', [(signal.SIGINT, 172), (signal.SIGTERM, 173)])
def test_signal_while_recording_still_closes_the_bag(repo_root, ros_env, tmp_path, sig, domain):
    env = ros_env(domain)
    out = tmp_path / 'interrupted'
    rec = _start(repo_root, env, tmp_path, f'out:={out}', f'topics:=["{contract.JOINT_STATES}", '
                 f'"{contract.COMMANDS}"]')
    pub = _publisher(env, 3000)
    try:
        assert pub.stdout.readline().strip() == 'publishing'
        time.sleep(0.8)
        rec.send_signal(sig)
        rec_out, rec_err = rec.communicate(timeout=15)
    finally:
        rec.kill(), pub.kill()
    assert rec.returncode == 0, rec_err
    assert _bag_line(rec_out) == str(out)
    assert (out / 'metadata.yaml').is_file()
    msgs = read_bag(out)
    assert set(msgs) == {contract.JOINT_STATES, contract.COMMANDS}
    assert 0 < len(msgs[contract.JOINT_STATES]) < 3000
    _check_content(msgs)  # no gaps from index 0 up to the interruption
    assert bag_info(out)['topics'][contract.JOINT_STATES]['count'] == len(msgs[contract.JOINT_STATES])


def test_existing_out_is_refused(repo_root, ros_env, tmp_path):
    out = tmp_path / 'taken'
    out.mkdir()
    rec = _start(repo_root, ros_env(174), tmp_path, f'out:={out}')
    rec_out, rec_err = rec.communicate(timeout=20)
    assert rec.returncode != 0
    assert f'{out} exists already' in rec_err
    assert 'bag:' not in rec_out
    assert list(out.iterdir()) == []


def test_unknown_topic_is_refused(repo_root, ros_env, tmp_path):
    rec = _start(repo_root, ros_env(175), tmp_path, f'out:={tmp_path / "x"}', 'topics:=["/nope"]')
    _, rec_err = rec.communicate(timeout=20)
    assert rec.returncode != 0 and "unknown topic(s) ['/nope']" in rec_err
    assert not (tmp_path / 'x').exists()


@pytest.mark.parametrize('param, message', [
    ('topics:=["/joint_states", "/joint_states"]', "topic(s) ['/joint_states'] given more than once"),
    ('drain_timeout_s:=-1.0', 'drain_timeout_s must be >= 0 s, got -1.0'),
    ('drain_timeout_s:=.nan', 'drain_timeout_s must be >= 0 s, got nan'),
])
def test_bad_recorder_parameters_are_refused_before_a_bag_exists(repo_root, ros_env, tmp_path, param, message):
    rec = _start(repo_root, ros_env(175), tmp_path, f'out:={tmp_path / "x"}', param)
    _, rec_err = rec.communicate(timeout=20)
    assert rec.returncode != 0 and message in rec_err, rec_err
    assert not (tmp_path / 'x').exists()


def test_read_bag_on_non_bag_folder(tmp_path):
    (tmp_path / 'notes.txt').write_text('hello')
    with pytest.raises(ValueError, match='no metadata.yaml and no .mcap') as err:
        read_bag(tmp_path)
    assert str(tmp_path) in str(err.value)
    with pytest.raises(ValueError, match='does not exist'):
        bag_info(tmp_path / 'missing')


def test_a_final_status_not_from_the_runs_simulator_is_ignored(repo_root, ros_env, tmp_path):
    """A spoofed final status (no counts; another run id) half-way neither ends the recording nor
    makes the bag score as complete; the simulator's own final status still ends it."""
    env = ros_env(204)
    out = tmp_path / 'spoofed'
    rec = _start(repo_root, env, tmp_path, f'out:={out}')
    pub = _publisher(env, N, 'status', 'spoof')
    try:
        rec_out, rec_err = rec.communicate(timeout=30)
        pub.communicate(timeout=10)
    finally:
        rec.kill(), pub.kill()
    assert rec.returncode == 0, rec_err
    assert rec_err.count('ignored a final /sim/status') == 2, rec_err
    msgs = read_bag(out)
    _check_content(msgs, N)                 # nothing lost after the spoof
    assert len(msgs[contract.SIM_STATUS]) == 4

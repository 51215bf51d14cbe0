"""tde-live (issue 21, item 3): a Foxglove WebSocket server on the loopback interface that forwards
the graph's topics as their CDR bytes with their ros2msg schemas, decimated, plus the markers. A
client speaking the Foxglove protocol (foxglove.sdk.v1) subscribes and decodes what comes with the
schemas the server advertised, through mcap_ros2's decoder (Foxglove's MCAP libraries)."""

import asyncio
import json
import re
import struct
import subprocess
import time

import pytest

from ros_helpers import exe, start, stop, wait_for_text

WANTED = ("/joint_states", "/tde/markers", "/robot_description")


def _decoder(channel):
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory

    assert channel["encoding"] == "cdr" and channel["schemaEncoding"] == "ros2msg", channel
    schema = Schema(id=channel["id"], name=channel["schemaName"], encoding="ros2msg", data=channel["schema"].encode())
    return DecoderFactory().decoder_for("cdr", schema)


async def _watch(url, seconds, late_topic, enough=(60, 20)):
    """Connect, subscribe to WANTED as each is advertised (`late_topic` only after the first
    /joint_states came), and decode every message with its channel's schema, for `seconds` or
    until `enough` joint states and marker arrays and the late topic came; {topic: [decoded]}."""
    import websockets

    got, subs, advertised, later = {}, {}, {}, []
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"]) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1"
        info = json.loads(await asyncio.wait_for(ws.recv(), 10))
        assert info["op"] == "serverInfo" and info["name"] == "tde-live", info
        end = time.monotonic() + seconds

        async def subscribe(ch):
            sid = len(subs) + 1
            subs[sid] = (ch["topic"], _decoder(ch))
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": sid, "channelId": ch["id"]}]}))

        while time.monotonic() < end:
            if (
                len(got.get("/joint_states", ())) >= enough[0]
                and len(got.get("/tde/markers", ())) >= enough[1]
                and got.get(late_topic)
            ):
                break
            try:
                msg = await asyncio.wait_for(ws.recv(), 0.5)
            except TimeoutError:
                continue
            if isinstance(msg, str):
                doc = json.loads(msg)
                for ch in doc.get("channels", []) if doc["op"] == "advertise" else []:
                    advertised[ch["topic"]] = ch
                    if ch["topic"] == late_topic:
                        later.append(ch)
                    elif ch["topic"] in WANTED:
                        await subscribe(ch)
                continue
            assert msg[0] == 1, msg[:1]  # MessageData: opcode, subscription id, log time, the CDR bytes
            sid, _log_time = struct.unpack_from("<IQ", msg, 1)
            topic, decode = subs[sid]
            got.setdefault(topic, []).append(decode(msg[13:]))
            if topic == "/joint_states" and later:
                await subscribe(later.pop())
    return got, advertised


def test_a_foxglove_client_gets_the_graph_live_and_decodes_it(ros_env, tmp_path):
    env = ros_env()
    live = start([exe("tde_viz", "tde-live"), "--ros-args", "-p", "port:=0"], env, tmp_path / "live.log")
    graph = None
    try:
        assert wait_for_text(tmp_path / "live.log", "serving ws://", timeout=30), (tmp_path / "live.log").read_text()
        url = re.search(r"serving (ws://\S+)", (tmp_path / "live.log").read_text()).group(1)
        assert url.startswith("ws://127.0.0.1:"), url  # loopback unless told otherwise
        graph = subprocess.Popen(
            [exe("tde_bringup", "tde-graph"), "--duration", "4", "--out", str(tmp_path / "bag")],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        t0 = time.monotonic()
        got, advertised = asyncio.run(_watch(url, 20.0, late_topic="/robot_description"))
        elapsed = time.monotonic() - t0
        _, err = graph.communicate(timeout=120)
        assert graph.returncode == 0, err[-3000:]
    finally:
        if graph is not None:
            stop(graph, timeout=30.0)  # SIGINT: tde-graph stops its nodes in order
        stop(live)
    # every topic of the graph advertised with its ros2msg schema
    assert {"/joint_states", "/tde/markers", "/tde/reference", "/effort_controller/commands"} <= set(advertised)
    assert advertised["/joint_states"]["schemaName"] == "sensor_msgs/msg/JointState"
    states, markers = got.get("/joint_states", []), got.get("/tde/markers", [])
    assert len(states) >= 60 and len(markers) >= 20, {t: len(v) for t, v in got.items()}
    assert all(list(s.name) == ["joint1", "joint2"] and len(s.position) == 2 for s in states)
    stamps = [s.header.stamp.sec * 10**9 + s.header.stamp.nanosec for s in states]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    # decimated to live_rate_hz (50 per wall-clock second), not the 1 kHz of the run
    assert len(states) <= 50 * elapsed + 5, (len(states), elapsed)
    namespaces = {m.ns for arr in markers for m in arr.markers}
    assert namespaces == {"arm", "joints", "trail", "desired_path", "error"}, namespaces
    arm = next(m for m in markers[-1].markers if m.ns == "arm")
    assert len(arm.points) == 4 and arm.header.frame_id == "world"  # root, joint 1, joint 2, end effector
    # the URDF, published once before the client subscribed to it, comes to the late subscriber
    (description,) = got["/robot_description"]
    assert description.data.lstrip().startswith("<?xml") or "<robot" in description.data


@pytest.mark.parametrize(
    "param, message",
    [
        ("port:=70000", "port must be in [0, 65535], got 70000"),
        ("live_rate_hz:=0.0", "live_rate_hz must be in [0.1, 1000], got 0.0"),
        ("host:=192.0.2.1", "cannot serve on 192.0.2.1:8765"),
    ],
)
def test_bad_settings_are_refused_by_name(ros_env, param, message):
    r = subprocess.run(
        [exe("tde_viz", "tde-live"), "--ros-args", "-p", param],
        env=ros_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert "Traceback" not in r.stderr

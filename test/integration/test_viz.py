"""The live view end to end: run_formation.sh --foxglove, a WebSocket client that subscribes and decodes the
scene, and the run's bag holding every topic of the Foxglove layout. Own ROS_DOMAIN_ID, localhost discovery."""

from __future__ import annotations

import asyncio
import base64
import json
import math
import os
import re
import struct
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest

from nmpc_formation.interfaces import scene_msgs
from support.paths import ROOT

pytestmark = pytest.mark.ros

RUN = str(ROOT / "scripts" / "run_formation.sh")
LAYOUT = ROOT / "config" / "foxglove" / "formation.json"
FOXGLOVE_ONLY = {"/viz/scene", "/viz/tf"}  # served by the SDK's WebSocket server, not on ROS
VEHICLES = {"leader", "F1", "F2"}


def _port(log: Path, proc: subprocess.Popen[str], timeout: float = 60.0) -> int:
    """The port the viz node's Foxglove server bound (its log line), waiting for the node to start."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if log.exists():
            m = re.search(r"Foxglove WebSocket server on ws://[\d.]+:(\d+)", log.read_text(errors="replace"))
            if m:
                return int(m.group(1))
        assert proc.poll() is None, f"the run ended before the Foxglove server started:\n{proc.communicate()}"
        time.sleep(0.2)
    raise AssertionError(f"no Foxglove server line in {log}")


def _decoder(channel: dict[str, Any]) -> Any:
    """A protobuf class for the channel, built from the FileDescriptorSet the server advertised (as Foxglove does)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


async def _watch(port: int, want: int) -> tuple[list[Any], list[dict[str, Any]]]:
    """Subscribe to /viz/scene and /viz/F1/output_error; ``want`` decoded scene updates and the JSON errors seen."""
    import websockets

    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"]) as ws:
        channels: dict[str, dict[str, Any]] = {}
        while not {"/viz/scene", "/viz/F1/output_error"} <= set(channels):
            msg = json.loads(await asyncio.wait_for(ws.recv(), 30))
            if msg.get("op") == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        scene, err = channels["/viz/scene"], channels["/viz/F1/output_error"]
        assert (scene["encoding"], scene["schemaName"]) == ("protobuf", "foxglove.SceneUpdate")
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": scene["id"]},
                                                                        {"id": 2, "channelId": err["id"]}]}))
        cls = _decoder(scene)
        updates, errors = [], []
        while len(updates) < want or not errors:
            data = await asyncio.wait_for(ws.recv(), 30)
            if isinstance(data, str):
                continue
            op, sub, _log_time = struct.unpack_from("<BIQ", data)
            assert op == 1  # message data
            if sub == 1:
                updates.append(cls.FromString(data[13:]))
            else:
                errors.append(json.loads(data[13:]))
        return updates, errors


def _layout_topics() -> set[str]:
    """Every topic the layout's panels read: 3D panel topics and the topic part of each message path."""
    cfg = json.loads(LAYOUT.read_text(encoding="utf-8"))["configById"]
    out: set[str] = set()
    for panel in cfg.values():
        out |= set(panel.get("topics", {}))
        out |= {re.match(r"(/[\w/]+)", p["value"]).group(1) for p in panel.get("paths", [])}  # type: ignore[union-attr]
    return out


DURATION_S = 90
"""Simulated seconds of the watched flight: lockstep flies ~150 steps/s, and a 30 s flight (2 s of wall time) was
over before the WebSocket client had subscribed."""


def test_foxglove_client_decodes_one_entity_per_vehicle_and_the_bag_has_the_layouts_topics(
        tmp_path: Path, domain_id: int) -> None:
    bag, logs = tmp_path / "bag", tmp_path / "logs"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    # NMPCF-M without radio: the predicted paths below come from the followers' local plans (publish_plan), not
    # from intents on the air (before, without radio the live view had no plan to draw)
    proc = subprocess.Popen([RUN, "--domain-id", str(domain_id), "--log-dir", str(logs), "--mode", "nmpcf-m",
                             "--no-intent", "--duration", str(DURATION_S), "--foxglove", "--foxglove-port", "0",
                             "--record", str(bag)],
                            env=env, cwd=str(ROOT), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = _port(logs / "viz.log", proc)
        updates, errors = asyncio.run(_watch(port, 3))
        out, err = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, f"{out}\n{err}"

    # watching changes nothing: the flight is the in-process one of the same (truncated) scenario
    import numpy as np

    from nmpc_formation.core.scenario import load_scenario
    from nmpc_formation.core.simulator import run_scenario

    ref = run_scenario(load_scenario(logs / "scenario.yaml"), "nmpcf-m")
    assert np.abs(np.load(logs / "simulator.npz")["states"] - ref.states).max() <= 1e-6

    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert "/F1/intent" not in types and types["/F1/plan"] == "trajectory_msgs/msg/MultiDOFJointTrajectory"
        truth: dict[tuple[str, int], tuple[float, float]] = {}
        for c, _, raw in reader.messages([c for c in reader.connections if c.topic.endswith("/truth/odom")]):
            m = reader.deserialize(raw, c.msgtype)
            k = round((m.header.stamp.sec * 1e9 + m.header.stamp.nanosec) / 1e8)
            truth[(c.topic.split("/")[1], k)] = (m.pose.pose.position.x, m.pose.pose.position.y)
        markers = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(
            [c for c in reader.connections if c.topic == "/viz/markers"])]
        n_err = sum(1 for _ in reader.messages([c for c in reader.connections if c.topic == "/viz/F1/output_error"]))

    # every scene update has one entity per vehicle, in the world frame, where the truth of that step put it
    for upd in updates:
        assert {e.id for e in upd.entities} == VEHICLES
        for e in upd.entities:
            assert e.frame_id == "world"
            k = round((e.timestamp.seconds * 1e9 + e.timestamp.nanos) / 1e8)
            x, y = truth[(e.id, k)]
            assert (e.arrows[0].pose.position.x, e.arrows[0].pose.position.y) == pytest.approx((x, y), abs=1e-9)
            assert len(e.lines[0].points) == 49  # the R_c circle
            assert math.hypot(e.lines[0].points[0].x - x, e.lines[0].points[0].y - y) == pytest.approx(30.0)
        f1 = next(e for e in upd.entities if e.id == "F1")
        assert [t.text for t in f1.texts][1:] == ["slot F1"] and len(f1.spheres) == 1
    assert any(len(next(e for e in u.entities if e.id == "F1").lines) >= 2 for u in updates)  # its predicted path
    assert all(abs(e["vector"]["x"]) < 300 for e in errors)

    # the bag (the project's recorder) opens with every ROS topic of the layout, with the expected types
    want = _layout_topics() - FOXGLOVE_ONLY
    assert want <= set(types), f"layout topics missing in the bag: {sorted(want - set(types))}"
    assert types["/viz/markers"] == scene_msgs.MARKER_ARRAY and types["/viz/F1/path"] == scene_msgs.PATH
    assert types["/viz/F1/output_error"] == scene_msgs.VECTOR3_STAMPED
    assert n_err >= 0.93 * DURATION_S * 10  # one per truth step (best-effort reader: a few may be lost)
    assert markers and {m.ns for m in markers[-1].markers} == set(scene_msgs.NAMESPACES)
    last = markers[-1]
    assert sorted(m.text for m in last.markers if m.ns == "slot_labels") == ["slot F1", "slot F2"]
    assert any(m.ns == "predicted_paths" and len(m.points) == 51 for m in last.markers)


@pytest.mark.parametrize(("params", "want"), [
    (["-p", "rate_hz:=0.0"], "viz: parameter 'rate_hz' = 0.0: must be a number > 0"),
    (["-p", "foxglove:=true", "-p", "foxglove_port:={busy}"],
     "viz: foxglove: cannot serve on 127.0.0.1:{busy} (FoxgloveError: Failed to bind port: Address already in use"),
])
def test_a_bad_parameter_or_a_busy_port_is_one_line_and_exit_2(domain_id: int, params: list[str], want: str) -> None:
    import socket
    import sys

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        argv = [sys.executable, "-m", "nmpc_formation.ros.viz_node", "--ros-args", "--params-file",
                str(ROOT / "config" / "ros" / "viz.yaml"), *[p.format(busy=port) for p in params]]
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        r = subprocess.run(argv, env=env, cwd=str(ROOT), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    lines = [x for x in r.stderr.splitlines() if x.startswith("viz:")]
    assert len(lines) == 1 and lines[0].startswith(want.format(busy=port)), r.stderr
    assert "Traceback" not in r.stderr


def test_the_live_view_shows_an_intruder_in_its_own_colour(tmp_path: Path, domain_id: int) -> None:
    """intruder_head_on.yaml to 40 s with --viz: /viz/markers (recorded) draws X1 where its truth is, magenta,
    labelled "X1 (intruder)", with no slot or plan; the flight is still the in-process one."""
    import numpy as np

    from nmpc_formation.core.scenario import load_scenario
    from nmpc_formation.core.scene import INTRUDER_COLOUR
    from nmpc_formation.core.simulator import run_scenario
    from nmpc_formation.launch import truncate_scenario

    path = truncate_scenario(str(ROOT / "config" / "scenarios" / "intruder_head_on.yaml"), 40.0,
                             tmp_path / "intruder.yaml")
    bag, logs = tmp_path / "bag", tmp_path / "logs"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    res = subprocess.run([RUN, "--domain-id", str(domain_id), "--log-dir", str(logs), "--scenario", path, "--viz",
                          "--record", str(bag)], env=env, cwd=str(ROOT), capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stdout + res.stderr
    ref = run_scenario(load_scenario(path), "auto")
    states = np.load(logs / "simulator.npz")["states"]
    assert np.array_equal(states, ref.states)

    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        markers = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(
            [c for c in reader.connections if c.topic == "/viz/markers"])]
    assert markers
    last = markers[-1].markers
    k = round((last[0].header.stamp.sec * 1e9 + last[0].header.stamp.nanosec) / 1e8)
    (label,) = [m for m in last if m.ns == "labels" and m.text == "X1 (intruder)"]
    (arrow,) = [m for m in last if m.ns == "vehicles" and m.id == label.id]
    assert (arrow.color.r, arrow.color.g, arrow.color.b) == pytest.approx(INTRUDER_COLOUR[:3])
    assert (arrow.pose.position.x, arrow.pose.position.y) == pytest.approx(tuple(states[k, 3, :2]), abs=1e-9)
    assert label.id not in {m.id for m in last if m.ns in ("slots", "predicted_paths")}

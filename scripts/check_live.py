#!/usr/bin/env python3
"""Watch a `teleassist trial --live` as the Foxglove app would, and check what arrives.

    python3 -m venv .venv-mcap && .venv-mcap/bin/pip install -r scripts/requirements-mcap.txt
    .venv-mcap/bin/python scripts/check_live.py -- target/release/teleassist trial \
        --scenario scenarios/door-feasibility.toml --start right \
        --operator operators/expert.toml --method dc-aa --duration 8

The script starts the command with `--live 127.0.0.1:PORT` on a free loopback port, connects
to it as a client of Foxglove's published WebSocket protocol (`foxglove.websocket.v1`, which
the SDK's server names `foxglove.sdk.v1`; spoken here with the `websockets` library), subscribes to /tf, /robot and
/assistance/state, and decodes every message it receives: the Foxglove topics with
Foxglove's published protobuf schemas (`foxglove-schemas-protobuf`), our own as JSON. It
checks that the advertised channels carry the schemas and encodings of the recording, that
/tf arrives in time order with one message per 50 Hz sample of the trial (as many as the
trial's "live served" line says it sent) and the robot's scene at the first sample, and that
the trial prints the same result as the same command without `--live` (run second).
Any mismatch is printed and the exit status is 1.
"""

import argparse
import asyncio
import base64
import json
import socket
import struct
import subprocess
import sys

import websockets
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

# Foxglove's WebSocket protocol (published as `foxglove.websocket.v1`); the SDK's server
# negotiates it as `foxglove.sdk.v1` (inline schemas in its advertisements) or `.v1.1`.
SUBPROTOCOL = "foxglove.sdk.v1"
WANTED = {
    "/tf": ("foxglove.FrameTransforms", "protobuf", FrameTransforms),
    "/robot": ("foxglove.SceneUpdate", "protobuf", SceneUpdate),
    "/assistance/state": ("teleassist.AssistanceState", "json", None),
}
MESSAGE_DATA = 0x01  # server binary opcode: subscription id u32, log time u64, payload


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def result_lines(stdout: str) -> list[str]:
    """The trial's printed result, without the lines that say how it was watched or timed."""
    return [
        line
        for line in stdout.splitlines()
        if not line.startswith(("live view", "live served", "wall time", "WBC tick", "wrote "))
    ]


async def watch(url: str, problems: list[str]) -> dict:
    received = {topic: [] for topic in WANTED}
    for _ in range(200):  # the server may still be starting
        try:
            ws = await websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None)
            break
        except OSError:
            await asyncio.sleep(0.1)
    else:
        problems.append(f"could not connect to {url}")
        return received
    async with ws:
        if ws.subprotocol != SUBPROTOCOL:
            problems.append(f"subprotocol {ws.subprotocol!r}, expected {SUBPROTOCOL}")
        subscriptions = {}
        next_id = 1
        while True:
            try:
                # Idle for 3 s once subscribed: the trial is over.
                raw = await asyncio.wait_for(ws.recv(), timeout=3.0 if subscriptions else 60.0)
            except (asyncio.TimeoutError, websockets.ConnectionClosed):
                break
            if isinstance(raw, str):
                msg = json.loads(raw)
                if msg.get("op") != "advertise":
                    continue
                wanted = []
                for channel in msg["channels"]:
                    topic = channel["topic"]
                    if topic not in WANTED:
                        continue
                    schema_name, encoding, _ = WANTED[topic]
                    if channel["schemaName"] != schema_name:
                        problems.append(f"{topic}: schema {channel['schemaName']!r}")
                    if channel["encoding"] != encoding:
                        problems.append(f"{topic}: encoding {channel['encoding']!r}")
                    if encoding == "protobuf":
                        # The schema travels as a base64 FileDescriptorSet.
                        if not base64.b64decode(channel["schema"]):
                            problems.append(f"{topic}: empty schema")
                    subscriptions[next_id] = topic
                    wanted.append({"id": next_id, "channelId": channel["id"]})
                    next_id += 1
                if wanted:
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": wanted}))
                continue
            if raw[0] != MESSAGE_DATA:
                continue
            sub_id, log_time = struct.unpack_from("<IQ", raw, 1)
            payload = raw[13:]
            topic = subscriptions.get(sub_id)
            if topic is None:
                problems.append(f"message for unknown subscription {sub_id}")
                continue
            decoder = WANTED[topic][2]
            if decoder is None:
                message = json.loads(payload)
            else:
                message = decoder()
                message.ParseFromString(payload)
            received[topic].append((log_time, message))
    return received


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--show", action="store_true", help="print the live trial's output")
    parser.add_argument("--port", type=int, help="the loopback port (default: a free one)")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="-- teleassist trial ...")
    args = parser.parse_args()
    command = [c for c in args.command if c != "--"]
    if not command:
        parser.error("give the trial command after --")
    port = args.port or free_port()
    live = command + ["--live", f"127.0.0.1:{port}", "--live-wait", "60"]
    process = subprocess.Popen(live, stdout=subprocess.PIPE, text=True)
    problems: list[str] = []
    received = asyncio.run(watch(f"ws://127.0.0.1:{port}", problems))
    stdout, _ = process.communicate(timeout=600)
    if args.show:
        print(stdout, end="")
    if process.returncode != 0:
        problems.append(f"the live trial exited with {process.returncode}")

    served = {}
    for line in stdout.splitlines():
        if line.startswith("live served"):
            for item in line.removeprefix("live served").split(","):
                topic, count = item.split()
                served[topic] = int(count)
    tf = received["/tf"]
    times = [t for t, _ in tf]
    if not tf:
        problems.append("no /tf message arrived")
    if times != sorted(times):
        problems.append("/tf arrived out of time order")
    if len(tf) != served.get("/tf"):
        problems.append(f"/tf: {len(tf)} received, the trial served {served.get('/tf')}")
    if len(received["/assistance/state"]) != served.get("/assistance/state"):
        problems.append("/assistance/state: not every message arrived")
    steps = {b - a for a, b in zip(times, times[1:])}
    if steps and steps != {20_000_000}:
        problems.append(f"/tf log-time steps {sorted(steps)[:5]} ns, expected 20 ms")
    for _, message in tf:
        if not message.transforms or message.transforms[0].parent_frame_id != "world":
            problems.append("a /tf message without transforms in world")
            break
    robot = received["/robot"]
    if not robot or not robot[0][1].entities:
        problems.append("no robot scene on /robot")
    elif times and robot[0][0] != times[0]:
        problems.append(f"/robot at {robot[0][0]} ns, the first sample at {times[0]} ns")

    # The same command without the live view (a study's `--live-trial` goes with `--live`).
    plain_command = []
    skip = False
    for c in command:
        if skip:
            skip = False
        elif c == "--live-trial":
            skip = True
        elif not c.startswith("--live-trial="):
            plain_command.append(c)
    plain = subprocess.run(plain_command, stdout=subprocess.PIPE, text=True, check=False)
    if result_lines(plain.stdout) != result_lines(stdout):
        problems.append(
            "the trial's result differs with --live:\n"
            + "\n".join(result_lines(stdout))
            + "\nwithout:\n"
            + "\n".join(result_lines(plain.stdout))
        )
    if problems:
        for p in problems:
            print(f"check_live: {p}", file=sys.stderr)
        return 1
    print(
        f"check_live: ok ({len(tf)} /tf, {len(robot)} /robot, "
        f"{len(received['/assistance/state'])} /assistance/state messages over "
        f"{SUBPROTOCOL}, decoded with foxglove-schemas-protobuf; same result as without --live)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

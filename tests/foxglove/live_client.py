"""A Foxglove WebSocket client that is not throwcell's code: it connects to a throwcell-foxglove
server with the subprotocol foxglove.sdk.v1, reads serverInfo and the advertised channels,
subscribes to every channel, and decodes every message against its channel's advertised schema
(JSON Schema or a protobuf FileDescriptorSet) until the server closes or --seconds pass.
Prints a JSON summary: the server's name, the channels with their schema encodings, the
messages decoded per channel, the scene's entity ids and any message that did not decode.

    python live_client.py ws://127.0.0.1:PORT [--seconds S]
"""

import argparse
import asyncio
import base64
import json
import struct
import sys
import time

import jsonschema
import websockets
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory


def protobuf_class(schema_name, schema_b64):
    """The message class of a protobuf channel, built from its FileDescriptorSet."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(schema_b64))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


class Channels:
    def __init__(self):
        self.by_id = {}
        self.decoders = {}
        self.counts = {}
        self.failures = []
        self.entities = set()

    def advertise(self, channels):
        for c in channels:
            self.by_id[c["id"]] = c
            if c["schemaEncoding"] == "jsonschema":
                schema = json.loads(c["schema"])
                validator = jsonschema.Draft7Validator(schema)
                self.decoders[c["id"]] = ("json", validator)
            elif c["schemaEncoding"] == "protobuf":
                self.decoders[c["id"]] = ("protobuf", protobuf_class(c["schemaName"], c["schema"]))
            else:
                self.failures.append(f"{c['topic']}: schema encoding {c['schemaEncoding']!r}")

    def decode(self, channel_id, payload):
        c = self.by_id[channel_id]
        kind, decoder = self.decoders[channel_id]
        try:
            if kind == "json":
                decoder.validate(json.loads(payload))
            else:
                msg = decoder.FromString(payload)
                if c["schemaName"] == "foxglove.SceneUpdate":
                    self.entities.update(e.id for e in msg.entities)
            self.counts[c["topic"]] = self.counts.get(c["topic"], 0) + 1
        except Exception as e:  # noqa: BLE001 -- every failure is reported
            if len(self.failures) < 20:
                self.failures.append(f"{c['topic']}: {e}")


async def run(url, seconds):
    channels = Channels()
    server_info = None
    subscriptions = {}
    deadline = time.monotonic() + seconds
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1", ws.subprotocol
        while time.monotonic() < deadline:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=max(0.1, deadline - time.monotonic()))
            except (asyncio.TimeoutError, websockets.ConnectionClosed):
                break
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg["op"] == "serverInfo":
                    server_info = msg
                elif msg["op"] == "advertise":
                    channels.advertise(msg["channels"])
                    subs = []
                    for c in msg["channels"]:
                        sub = len(subscriptions) + 1
                        subscriptions[sub] = c["id"]
                        subs.append({"id": sub, "channelId": c["id"]})
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            elif frame and frame[0] == 0x01:
                sub, _log_time = struct.unpack_from("<IQ", frame, 1)
                if sub in subscriptions:
                    channels.decode(subscriptions[sub], frame[13:])
    return {
        "server": server_info and server_info.get("name"),
        "channels": {c["topic"]: c["schemaEncoding"] for c in channels.by_id.values()},
        "schemas": {c["topic"]: c["schemaName"] for c in channels.by_id.values()},
        "counts": channels.counts,
        "entities": sorted(channels.entities),
        "failures": channels.failures,
    }


def main():
    p = argparse.ArgumentParser()
    p.add_argument("url")
    p.add_argument("--seconds", type=float, default=120.0)
    a = p.parse_args()
    # The server may need a moment to listen.
    for _ in range(100):
        try:
            summary = asyncio.run(run(a.url, a.seconds))
            break
        except OSError:
            time.sleep(0.1)
    else:
        sys.exit(f"cannot connect to {a.url}")
    print(json.dumps(summary))


if __name__ == "__main__":
    main()

"""Reads a foxglove.mcap with decoders that are not throwcell's: the `mcap` reader with
mcap-protobuf-support for protobuf channels and jsonschema for JSON ones. Prints a JSON summary:
each channel's schema name, schema and message encodings, messages decoded, the scene's entity
ids, the first and last log times, and any message that did not decode.

    python check_mcap.py FILE
"""

import json
import sys

import jsonschema
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def main():
    path = sys.argv[1]
    summary = {"channels": {}, "counts": {}, "entities": set(), "failures": [], "log_times": []}
    validators = {}
    proto = DecoderFactory()
    proto_decoders = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            topic = channel.topic
            summary["channels"][topic] = {
                "schema": schema.name,
                "schema_encoding": schema.encoding,
                "message_encoding": channel.message_encoding,
            }
            try:
                if schema.encoding == "jsonschema":
                    if channel.id not in validators:
                        validators[channel.id] = jsonschema.Draft7Validator(json.loads(schema.data))
                    validators[channel.id].validate(json.loads(message.data))
                elif schema.encoding == "protobuf":
                    if channel.id not in proto_decoders:
                        proto_decoders[channel.id] = proto.decoder_for(channel.message_encoding, schema)
                    msg = proto_decoders[channel.id](message.data)
                    if schema.name == "foxglove.SceneUpdate":
                        summary["entities"].update(e.id for e in msg.entities)
                else:
                    raise ValueError(f"schema encoding {schema.encoding!r}")
                summary["counts"][topic] = summary["counts"].get(topic, 0) + 1
                summary["log_times"].append(message.log_time)
            except Exception as e:  # noqa: BLE001 -- every failure is reported
                if len(summary["failures"]) < 20:
                    summary["failures"].append(f"{topic}: {e}")
    times = summary.pop("log_times")
    summary["first_log_time"] = min(times) if times else None
    summary["last_log_time"] = max(times) if times else None
    summary["entities"] = sorted(summary["entities"])
    print(json.dumps(summary))


if __name__ == "__main__":
    main()

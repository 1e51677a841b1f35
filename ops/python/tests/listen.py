"""Listens to topics of a running cell as onlookers and prints every sample as one JSON line,
{"topic", "hex" (the sample's bytes), "sample" (its fields; NaN and infinities as null)}, until
it has N samples of --until's topic or nothing came for --timeout seconds. For the end-to-end tests.

    python ops/python/tests/listen.py RUN_DIR --topic arm/state --topic throw/outcome --until throw/outcome=3
"""

import argparse
import ctypes
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import throwcell_bus as tc  # noqa: E402


def finite(value):
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("cell")
    parser.add_argument("--topic", action="append", required=True)
    parser.add_argument("--until", required=True, help="TOPIC=N")
    parser.add_argument("--timeout", type=float, default=30.0)
    args = parser.parse_args()
    until, count = args.until.split("=")
    with tc.open_cell(args.cell, node_name="listen-py") as cell:
        onlookers = [cell.onlooker(t, block=False) for t in args.topic]
        print(json.dumps({"ready": cell.name}), flush=True)
        seen = 0
        last = time.monotonic()
        while seen < int(count) and time.monotonic() - last < args.timeout:
            idle = True
            for o in onlookers:
                while (sample := o.try_recv()) is not None:
                    idle = False
                    seen += o.topic.name == until
                    line = {
                        "topic": o.topic.name,
                        "hex": ctypes.string_at(ctypes.addressof(sample), ctypes.sizeof(sample)).hex(),
                        "sample": finite(tc.as_dict(sample)),
                    }
                    print(json.dumps(line), flush=True)
            if idle:
                time.sleep(0.0002)
            else:
                last = time.monotonic()
    return 0 if seen >= int(count) else 1


if __name__ == "__main__":
    sys.exit(main())

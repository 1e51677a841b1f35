"""Prints each throw's outcome of a running cell as vision measures it (topic throw/outcome).

    "$(ops/python/venv)" ops/python/examples/outcomes.py [CELL | RUN_DIR] [--count N] [--timeout S]

Without CELL or RUN_DIR it joins the newest run's cell under $THROWCELL_RUNS or ./runs. It listens
as an onlooker, so the cell never waits for it. Ends after N outcomes, after S seconds without
one, or on Ctrl-C.
"""

import argparse
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import throwcell_bus as tc  # noqa: E402


def line(o):
    """One outcome as a line: its throw, status and measured z (φ in degrees, as the runs write it)."""
    status = tc.ThrowStatus(o.status).name if o.status in tc.ThrowStatus._value2member_map_ else o.status
    x, y, phi, y_dot = o.z
    return (
        f"throw {o.header.throw_id}: {status}, x {x:.4f} m, y {y:.4f} m, phi {math.degrees(phi):.2f} deg, "
        f"y_dot {y_dot:.4f} m/s, {o.samples} of {o.frames_received} frames"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cell", nargs="?", help="the cell's name or a run directory")
    parser.add_argument("--count", type=int, help="stop after this many outcomes")
    parser.add_argument("--timeout", type=float, help="stop after this many seconds without one")
    args = parser.parse_args()
    try:
        cell = tc.open_cell(args.cell, node_name="outcomes-py")
    except tc.NoCell as e:
        sys.exit(f"outcomes.py: {e}")
    seen = 0
    with cell:
        outcomes = cell.onlooker(tc.ThrowOutcome)
        print(f"cell {cell.name}", flush=True)
        while args.count is None or seen < args.count:
            o = outcomes.recv(timeout=args.timeout)
            if o is None:
                break
            print(line(o), flush=True)
            seen += 1
    return 0 if seen > 0 else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)

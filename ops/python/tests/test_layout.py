"""Each ctypes structure of throwcell_bus has the size, the fields and the field offsets of its Rust
type, as `throwcell-topics --layout` states them, and each topic its type.

    python ops/python/tests/test_layout.py [LAYOUT.json]

Without LAYOUT.json it runs `ops/topics --layout` (which builds the tool).
"""

import ctypes
import json
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

import throwcell_bus as tc  # noqa: E402


def rust_layout():
    path = os.environ.get("THROWCELL_LAYOUT")
    if path:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    tool = os.path.join(HERE, "..", "..", "topics")
    return json.loads(subprocess.run([tool, "--layout"], check=True, capture_output=True).stdout)


class Layout(unittest.TestCase):
    layout = None

    @classmethod
    def setUpClass(cls):
        cls.layout = rust_layout()

    def test_every_structure_has_the_rust_size_and_offsets(self):
        for name, rust in self.layout["structures"].items():
            with self.subTest(structure=name):
                cls = getattr(tc, name)
                self.assertEqual(ctypes.sizeof(cls), rust["size"])
                self.assertEqual([f[0] for f in cls._fields_], [f["name"] for f in rust["fields"]])
                for f in rust["fields"]:
                    field = getattr(cls, f["name"])
                    self.assertEqual((field.offset, field.size), (f["offset"], f["size"]), f["name"])

    def test_every_topic_has_its_type(self):
        self.assertEqual(sorted(tc.TOPICS), sorted(self.layout["topics"]))
        for topic, rust in self.layout["topics"].items():
            with self.subTest(topic=topic):
                cls = tc.TOPICS[topic].type
                self.assertEqual(cls.__name__, rust["type"])
                self.assertEqual(cls.type_name(), rust["type_name"])
                self.assertEqual(cls.TOPIC, topic)
                self.assertIs(tc.topic_of(cls), tc.TOPICS[topic])

    def test_codes_name_their_enums(self):
        self.assertEqual(tc.ThrowStatus(0).name, "Fitted")
        self.assertEqual(tc.PlanRefusal(0).name, "None")
        outcome = tc.ThrowOutcome(status=3)
        self.assertEqual(tc.as_dict(outcome)["status"], "Lost")
        outcome.status = 99
        self.assertEqual(tc.as_dict(outcome)["status"], 99)

    def test_cell_names_and_run_directories(self):
        self.assertEqual(tc.cell_name("north-1"), "north-1")
        for bad in ["", "a_b", "a/b", "x" * 25]:
            with self.assertRaises(tc.NoCell):
                tc.cell_name(bad)
        with tempfile.TemporaryDirectory() as root:
            run = os.path.join(root, "run-1")
            os.makedirs(os.path.join(run, "logs"))
            with self.assertRaises(tc.NoCell):
                tc.cell_name(run)
            with open(os.path.join(run, "cell"), "w", encoding="utf-8") as f:
                f.write("throwcell-42\n")
            self.assertEqual(tc.cell_name(run), "throwcell-42")
            self.assertEqual(tc.newest_run(root), run)
            self.assertIsNone(tc.newest_run(os.path.join(root, "none")))


if __name__ == "__main__":
    if len(sys.argv) > 1 and not sys.argv[1].startswith("-"):
        os.environ["THROWCELL_LAYOUT"] = sys.argv.pop(1)
    unittest.main()

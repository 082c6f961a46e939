#!/usr/bin/python3
"""Rewrites the parameter tables of docs/ros.md and docs/plc_protocol.md from the schemas, as
`oddrive parameters NODE` prints them (tests/test_settings.cpp and test_bridge_settings.cpp fail
while a table differs from its schema: run this after changing a parameter).

usage: scripts/update_parameter_tables.py [--oddrive build/bin/oddrive]
"""
import argparse
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TABLES = {  # file: [(node, begin marker, end marker)]
    "docs/ros.md": [(n, f"<!-- parameters of {n}: oddrive parameters {n} -->\n",
                     f"<!-- end of {n}'s parameters -->")
                    for n in ("drive_node", "planner_node", "markers_node", "physics_node")],
    "docs/plc_protocol.md": [("plc_bridge", "<!-- the bridge's settings: plc_bridge --print-schema -->\n",
                              "<!-- end of the bridge's settings -->")],
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--oddrive", default=os.path.join(ROOT, "build", "bin", "oddrive"))
    args = ap.parse_args()
    for doc, tables in TABLES.items():
        path = os.path.join(ROOT, doc)
        text = open(path).read()
        for node, begin, end in tables:
            table = subprocess.run([args.oddrive, "parameters", node], check=True,
                                   capture_output=True, text=True).stdout
            a, b = text.find(begin), text.find(end)
            if a < 0 or b < 0:
                sys.exit(f"{doc}: the markers of {node}'s table are missing")
            text = text[:a + len(begin)] + table + text[b:]
        open(path, "w").write(text)
        print(f"updated {doc}")


if __name__ == "__main__":
    main()

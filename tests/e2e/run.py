#!/usr/bin/python3
"""The whole stack offline, end to end: the paper's experiments closed loop through
planner/drive_node -> LCM -> plc_bridge -> UDP -> physics_node, recorded as bags and lcm-logger
logs, judged from them, plotted, shown in RViz pictures, and the fault drills.

Runs in a private network namespace (it re-executes itself under `unshare -n`; root), with one
roscore for the session. Per run it writes OUT/NAME.bag, NAME.lcmlog, NAME.json (figures and
checks), NAME.png (plots) and, with --render, NAME.<moment>.png (RViz); OUT/summary.json has them
all. Exits 1 if any check fails. `make demo-ros` runs everything; `--short` is CI's subset.

usage: tests/e2e/run.py [--short] [--only NAME ...] [--out DIR] [--render] [--junit FILE]
"""
import argparse
import json
import os
import sys
import time
import traceback
from xml.sax.saxutils import escape

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import netns  # noqa: E402

# CI's subset (a few minutes): the reversal both ways, one fault drill, pictures of one bag.
SHORT = ["reversal_uncompensated", "reversal_compensated", "drill_drive_node_killed"]
SHORT_RENDER = ["reversal_compensated"]


def junit(path, results):
    cases = []
    for name, s in results.items():
        for c in s.get("checks", []):
            body = "" if c["ok"] else f'<failure message="{escape(c["detail"], {chr(34): "&quot;"})}"/>'
            cases.append(f'  <testcase classname="e2e.{name}" name="{escape(c["name"])}">{body}'
                         f'<system-out>{escape(c["detail"])}</system-out></testcase>')
    fails = sum(not c["ok"] for s in results.values() for c in s.get("checks", []))
    with open(path, "w") as f:
        f.write(f'<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name="e2e" tests="{len(cases)}"'
                f' failures="{fails}" errors="0">\n' + "\n".join(cases) + "\n</testsuite>\n")


def main():
    import drills
    import experiments
    import render

    runs = dict(experiments.EXPERIMENTS, **drills.DRILLS)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="runs: " + ", ".join(runs))
    ap.add_argument("--short", action="store_true", help=f"CI's subset: {', '.join(SHORT)}")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="these runs only")
    ap.add_argument("--out", default="build/e2e", help="output folder (default: build/e2e)")
    ap.add_argument("--render", action="store_true", help="RViz pictures of each bag (Xvfb)")
    ap.add_argument("--junit", help="also write the checks as a JUnit XML file")
    root = os.path.dirname(os.path.dirname(os.path.realpath(HERE)))  # tests/e2e -> the root
    ap.add_argument("--oddrive", default=os.path.join(root, "build", "bin", "oddrive"))
    ap.add_argument("--port", type=int, default=11351, help="roscore's port")
    netns.enter()
    args = ap.parse_args()
    # Paths given on the command line are the caller's, relative to this process's working
    # directory; the processes started below run elsewhere (roslaunch's nodes in ROS_HOME).
    args.out = os.path.abspath(args.out)
    args.junit = args.junit and os.path.abspath(args.junit)
    # ROS's files of the session (roscore's pid file, rospack's cache, the nodes' logs) stay
    # with its results: OUT/ros_home/log has each run's roslaunch logs.
    os.environ["ROS_HOME"] = os.path.join(args.out, "ros_home")
    names = args.only or (SHORT if args.short else list(runs))
    unknown = [n for n in names if n not in runs]
    if unknown:
        ap.error(f"unknown run {', '.join(unknown)}; runs: {', '.join(runs)}")
    os.makedirs(args.out, exist_ok=True)

    import stack
    master = stack.Master(args.port, args.out)
    results = {}
    t_start = time.monotonic()
    try:
        from live import Live

        class Ctx:
            pass
        ctx = Ctx()
        ctx.out, ctx.oddrive, ctx.live = args.out, os.path.abspath(args.oddrive), Live()
        for i, name in enumerate(names, 1):
            print(f"e2e [{i}/{len(names)}] {name}", flush=True)
            try:
                results[name] = runs[name](ctx)
            except Exception as e:  # a run that breaks is a failed check, the others go on
                traceback.print_exc()
                results[name] = {"name": name, "ok": False, "checks": [
                    {"name": "runs", "ok": False, "detail": f"{type(e).__name__}: {e}"}]}
        if args.render:
            only = SHORT_RENDER if args.short else None
            results.update(render.render_all(results, args.out, args.port + 1, only))
    finally:
        master.stop()
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(results, f, indent=2, default=float)
    if args.junit:
        junit(args.junit, results)
    checks = [c for s in results.values() for c in s.get("checks", [])]
    failed = [f"{n}: {c['name']}: {c['detail']}" for n, s in results.items()
              for c in s.get("checks", []) if not c["ok"]]
    print(f"e2e: {len(results)} runs, {len(checks) - len(failed)} of {len(checks)} checks hold, "
          f"{time.monotonic() - t_start:.0f} s; results in {args.out}/summary.json")
    for f in failed:
        print(f"  FAILED {f}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()

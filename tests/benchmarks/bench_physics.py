#!/usr/bin/python3
"""make bench-physics: physics_node paced at 1 kHz while plc_bridge runs beside it, through
sim.launch plc:=physics in a private network namespace (root, for unshare): the step lateness
(p50, p99, max against the absolute deadlines), overruns per minute (a step more than a period
late), the steps skipped, and the CPU use of physics_node and plc_bridge, once with the
simulation thread at normal priority and once with SCHED_FIFO.

The robot drives meanwhile (a slow turn through cmd_vel), so that the contacts and the drives'
loops are busy as in use. The figures come from physics_node's and plc_bridge's own summaries,
printed when they stop.
"""
import argparse
import os
import re
import signal
import subprocess
import sys
import time

# The private network namespace's helper lives with the e2e harness (tests/e2e).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "e2e"))
import netns  # noqa: E402
from bench_common import cpu_seconds
from stack import start_roscore  # noqa: E402

LOG = "/tmp/odd_bench_physics.log"
SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(seconds, priority, env):
    procs = []
    log = open(LOG, "w")
    cpu = {}
    try:
        # Up before roslaunch: one started earlier declares a run_id of its own and then fails.
        procs.append(start_roscore(11341, subprocess.DEVNULL, env))
        # config/physics.yaml with the priority of this run.
        cfg = "/tmp/odd_bench_physics.yaml"
        with open(os.path.join(SOURCE, "config/physics.yaml")) as src:
            text = src.read()
        with open(cfg, "w") as out:
            out.write(re.sub(r"^realtime_priority: *\d+", f"realtime_priority: {priority}", text,
                             flags=re.M))
        procs.append(subprocess.Popen(
            ["roslaunch", "offset_diff_drive", "sim.launch", "plc:=physics",
             f"physics_config:={cfg}"], env=env, stdout=log, stderr=subprocess.STDOUT,
            start_new_session=True))
        time.sleep(8)
        pids = {name: int(subprocess.check_output(["pgrep", "-n", "-x", name]).split()[0])
                for name in ("physics_node", "plc_bridge")}
        twist = "{linear: {x: 0.2}, angular: {z: 0.2}}"
        procs.append(subprocess.Popen(
            ["rostopic", "pub", "-r", "20", "cmd_vel", "geometry_msgs/Twist", twist], env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        c0 = {n: cpu_seconds(p) for n, p in pids.items()}
        t0 = time.monotonic()
        next_line = t0 + 15
        while time.monotonic() - t0 < seconds:
            time.sleep(1)
            if time.monotonic() >= next_line:
                print(f"  ... {time.monotonic() - t0:.0f} of {seconds:.0f} s", flush=True)
                next_line += 15
        wall = time.monotonic() - t0
        cpu = {n: (cpu_seconds(p) - c0[n]) / wall for n, p in pids.items()}
    finally:
        for p in reversed(procs):
            try:
                os.killpg(p.pid, signal.SIGINT)
                p.wait(timeout=30)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                os.killpg(p.pid, signal.SIGKILL)
        log.close()
    phys, bridge = summaries(open(LOG).read(), LOG)
    return phys, bridge, cpu


def summaries(text, where="the launch log"):
    """The run summaries physics_node and plc_bridge print when they stop, as regex matches
    (physics: 1 seconds, 2-5 lateness p50/p99/p99.9/max, 6-8 step p50/p99/max, 9 overruns,
    10 per minute, 11 skipped; bridge: 1-4 lateness p50/p99/p99.9/max [us])."""
    phys = re.search(r"physics_node: stopped after ([\d.]+) s: .*?lateness us p50 (\d+) p99 (\d+) "
                     r"p99\.9 (\d+) max (\d+); step us p50 (\d+) p99 (\d+) max (\d+); overruns "
                     r"(\d+) \(([\d.]+) per minute\), steps skipped (\d+)", text)
    bridge = re.search(r"plc_bridge: stopped: .*?lateness us p50 (\d+) p99 (\d+) p99\.9 (\d+) "
                       r"max (\d+)", text)
    if not phys or not bridge:
        sys.exit(f"no summary from physics_node or plc_bridge (see {where})")
    return phys, bridge


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--priority", type=int, default=10,
                    help="SCHED_FIFO priority of the second run (the bridge runs at 80)")
    netns.enter()
    args = ap.parse_args()
    env = dict(os.environ, ROS_MASTER_URI="http://localhost:11341", ROS_HOSTNAME="localhost",
               PYENV_VERSION="system")
    os.environ.update(env)
    for priority in (0, args.priority):
        what = "normal priority" if priority == 0 else f"SCHED_FIFO {priority}"
        print(f"bench-physics: {args.seconds:.0f} s driving, simulation thread at {what}",
              flush=True)
        phys, bridge, cpu = run(args.seconds, priority, env)
        print(f"  physics_node step lateness: p50 {phys[2]} us, p99 {phys[3]} us, p99.9 "
              f"{phys[4]} us, max {phys[5]} us; step time p50 {phys[6]} us, p99 {phys[7]} us; "
              f"overruns {phys[9]} ({phys[10]} per minute), steps skipped {phys[11]}")
        print(f"  plc_bridge beside it: lateness p50 {bridge[1]} us, p99 {bridge[2]} us, max "
              f"{bridge[4]} us")
        print(f"  CPU: physics_node {100 * cpu['physics_node']:.1f} %, plc_bridge "
              f"{100 * cpu['plc_bridge']:.1f} % of one core", flush=True)


if __name__ == "__main__":
    main()

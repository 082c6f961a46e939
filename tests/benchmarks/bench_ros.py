#!/usr/bin/python3
"""make bench-ros: the latency from a cmd_vel message to the first UDP frame that carries it, and
drive_node's CPU use at 250 Hz, with sim.launch (plc_emulator + plc_bridge) in a private network
namespace (root, for unshare).

Each cmd_vel turns the platform only, at a rate no other message has (steps of 1e-4 rad/s, far
within the acceleration limit), so the frame that carries it is the first one the emulator
records with that platform rate; its arrival is the kernel's receive stamp, on the same
CLOCK_MONOTONIC as the publish time. The bridge holds the newest command and sends one frame per
4 ms period, so the median cannot be below the time to the next period boundary (2 ms on average).
With --dynamic-limits drive_node runs its dynamic limiter (config/drive.yaml with
dynamic_limits: true): the CPU it adds per period is the limiter's inverse dynamics. With
--publish-rate its outputs (odom, tf, joint_states, chassis_state) come at another rate, which is
most of what its CPU costs beside the periods.

The CPU is judged per window (--window, 10 s): the median of the windows and how many are under
the bound (3 % of a core), and beside each window plc_bridge's in the same seconds. The bridge
carries the same LCM traffic and the UDP link without ROS, so drive_node's share against it
tells the drive's cost from the VM's, whose wake-ups cost a quarter more on some days than on
others.
"""
import argparse
import math
import os
import random
import re
import signal
import statistics
import subprocess
import sys
import time

# The private network namespace's helper lives with the e2e harness (tests/e2e).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "e2e"))
import netns  # noqa: E402
from bench_common import cpu_seconds, frame_latencies, thread_cpu_seconds
from stack import start_roscore  # noqa: E402

RECORD = "/tmp/odd_bench_ros.rec"
PERIODS = "drive_periods"  # drive_node's LCM thread: its periods and its outputs
BOUND = 0.03  # of a core: what drive_node at 250 Hz is to stay under


def drive_config(dynamic_limits, publish_rate):
    """config/drive.yaml with dynamic_limits turned on and publish_rate set (None: as there), as
    a file of its own; None when both are as there."""
    if not dynamic_limits and publish_rate is None:
        return None
    source = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir,
                          "config", "drive.yaml")
    with open(source) as f:
        text = f.read()
    if dynamic_limits:
        if "\ndynamic_limits: false" not in text:
            sys.exit("bench-ros: config/drive.yaml has no 'dynamic_limits: false' line to turn on")
        text = text.replace("\ndynamic_limits: false", "\ndynamic_limits: true", 1)
    if publish_rate is not None:
        text, n = re.subn(r"(?m)^publish_rate: *[0-9.]+", f"publish_rate: {publish_rate:g}", text,
                          count=1)
        if n != 1:
            sys.exit("bench-ros: config/drive.yaml has no 'publish_rate:' line to set")
    path = "/tmp/odd_bench_ros_drive.yaml"
    with open(path, "w") as f:
        f.write(text)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=20.0, help="cmd_vel messages per second")
    ap.add_argument("--window", type=float, default=10.0,
                    help="seconds of each CPU window (the median of the windows is judged)")
    ap.add_argument("--dynamic-limits", action="store_true",
                    help="drive_node with its dynamic limiter on")
    ap.add_argument("--publish-rate", type=float, default=None,
                    help="drive_node's publish_rate [Hz] (default: config/drive.yaml's, 50)")
    netns.enter()
    args = ap.parse_args()
    if not (math.isfinite(args.rate) and 0 < args.rate <= 250):
        sys.exit(f"bench-ros: --rate {args.rate:g} must be in (0, 250] messages a second")
    if args.publish_rate is not None and not (1 <= args.publish_rate <= 250):
        sys.exit(f"bench-ros: --publish-rate {args.publish_rate:g} must be in [1, 250] Hz, as "
                 f"drive_node's publish_rate")
    if not (math.isfinite(args.seconds) and math.isfinite(args.window)
            and 1 <= args.window <= args.seconds):
        sys.exit(f"bench-ros: --window {args.window:g} must be in [1, --seconds {args.seconds:g}] s")
    env = dict(os.environ, ROS_MASTER_URI="http://localhost:11311", ROS_HOSTNAME="localhost",
               PYENV_VERSION="system")
    os.environ.update(env)
    procs = []
    try:
        # Up before roslaunch: one started earlier declares a run_id of its own and then fails.
        procs.append(start_roscore(11311, subprocess.DEVNULL, env))
        launch = ["roslaunch", "offset_diff_drive", "sim.launch",
                  f"emulator_args:=--record {RECORD}"]
        config = drive_config(args.dynamic_limits, args.publish_rate)
        if config:
            launch.append(f"drive_config:={config}")
        procs.append(subprocess.Popen(
            launch, env=env, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, start_new_session=True))
        import rospy
        from geometry_msgs.msg import Twist
        rospy.init_node("bench_ros", anonymous=True, disable_signals=True)
        pub = rospy.Publisher("cmd_vel", Twist, queue_size=10, tcp_nodelay=True)
        time.sleep(6)
        pid = int(subprocess.check_output(["pgrep", "-n", "-x", "drive_node"]).split()[0])
        bridge = int(subprocess.check_output(["pgrep", "-n", "-x", "plc_bridge"]).split()[0])
        print(f"bench-ros: {args.seconds:.0f} s of cmd_vel at {args.rate:.0f} Hz, "
              f"drive_node pid {pid}, dynamic limiter {'on' if args.dynamic_limits else 'off'}"
              + (f", publish_rate {args.publish_rate:g} Hz" if args.publish_rate else ""),
              flush=True)
        sent = []
        cpu0, threads0, bridge0 = cpu_seconds(pid), thread_cpu_seconds(pid), cpu_seconds(bridge)
        if PERIODS not in threads0:
            sys.exit(f"bench-ros: drive_node has no thread named {PERIODS} (an older build?)")
        wall0 = time.monotonic()
        marks = [(wall0, cpu0, bridge0)]  # (time, drive_node's CPU, plc_bridge's) per window
        k = 0
        next_t = time.monotonic()
        while time.monotonic() - wall0 < args.seconds:
            if time.monotonic() - marks[-1][0] >= args.window:
                marks.append((time.monotonic(), cpu_seconds(pid), cpu_seconds(bridge)))
            k += 1
            wz = 0.1 + 1e-4 * (k % 200)  # distinct from its neighbours
            msg = Twist()
            msg.angular.z = wz
            t_pub = time.monotonic_ns()
            pub.publish(msg)
            sent.append((t_pub, wz))
            # A random phase against the bridge's 4 ms grid: 50 ms would always land alike.
            next_t += 1.0 / args.rate + random.uniform(0.0, 0.004)
            time.sleep(max(0.0, next_t - time.monotonic()))
        wall = time.monotonic() - wall0
        marks.append((time.monotonic(), cpu_seconds(pid), cpu_seconds(bridge)))
        cpu = (cpu_seconds(pid) - cpu0) / wall
        threads = thread_cpu_seconds(pid)
        periods = (threads.get(PERIODS, 0.0) - threads0.get(PERIODS, 0.0)) / wall
        bridge_cpu = (cpu_seconds(bridge) - bridge0) / wall
        time.sleep(0.5)
    finally:
        for p in reversed(procs):
            try:
                os.killpg(p.pid, signal.SIGINT)
                p.wait(timeout=20)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                os.killpg(p.pid, signal.SIGKILL)
    frames = []
    with open(RECORD) as f:
        lines = f.read().splitlines()
    if lines and len(lines[-1].split()) != 7:
        lines.pop()  # cut short by the emulator's stop
    for line in lines:
        t, _, _, _, _, _, platform = line.split()
        frames.append((int(t), float(platform)))
    latencies = frame_latencies(sent, frames, window=100)
    if len(latencies) < 0.9 * len(sent):
        sys.exit(f"bench-ros: only {len(latencies)} of {len(sent)} commands found in the frames")
    p99 = latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))]
    print(f"cmd_vel -> UDP frame: {len(latencies)} commands, median "
          f"{statistics.median(latencies):.2f} ms, p99 {p99:.2f} ms, max {latencies[-1]:.2f} ms "
          f"(period 4 ms)")
    print(f"drive_node CPU: {100 * cpu:.2f} % of one core at 250 periods/s, dynamic limiter "
          f"{'on' if args.dynamic_limits else 'off'}")
    print(f"  its thread {PERIODS} (the feedback's receipt, the drive's step, the command's "
          f"send, the outputs' serialisation) {100 * periods:.2f} %, the others (roscpp's: the "
          f"sockets' writes, the periods a cmd_vel starts) "
          f"{100 * (cpu - periods):.2f} %; plc_bridge in the same window {100 * bridge_cpu:.2f} %"
          f" (the same LCM traffic, the UDP link, no ROS; drive_node "
          f"{cpu / max(bridge_cpu, 1e-9):.2f} times as much)")
    if len(marks) > 2 and marks[-1][0] - marks[-2][0] < 0.5 * args.window:
        del marks[-2]  # a last window shorter than half of one goes into the one before
    windows = [((b[1] - a[1]) / (b[0] - a[0]), (b[2] - a[2]) / (b[0] - a[0]))
               for a, b in zip(marks, marks[1:])]
    drive = [d for d, _ in windows]
    ratios = [d / max(b, 1e-9) for d, b in windows]
    under = sum(d < BOUND for d in drive)
    print(f"  per window of {args.window:g} s (the last up to half a window longer), drive_node "
          f"(plc_bridge): "
          + ", ".join(f"{100 * d:.2f} ({100 * b:.2f})" for d, b in windows) + " %")
    print(f"  median {100 * statistics.median(drive):.2f} % of a core, {under} of {len(drive)} "
          f"windows under {100 * BOUND:.0f} %; against plc_bridge median "
          f"{statistics.median(ratios):.2f} times")


if __name__ == "__main__":
    main()

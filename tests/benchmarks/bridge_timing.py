#!/usr/bin/python3
"""Timing of plc_bridge's loop against cyclictest on this kernel (make bench-bridge).

For each phase (idle, then under stress-ng CPU load) it alternates SLICES runs of plc_bridge
against plc_emulator and of cyclictest at the same period, priority and CPU, SECONDS/SLICES each,
so that both meet the machine's noise alike; it prints each slice's lateness (p50, p99, p99.9,
max, in microseconds), the median of the slices' p99 and the worst maximum, and their ratio. cyclictest is the
reference for what this kernel allows in the same session. Runs in a private network namespace
(it re-executes itself under `unshare -n`); needs root for SCHED_FIFO and the namespace.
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


def percentiles_from_histogram(hist: dict, overflow_max: float):
    total = sum(hist.values())
    if total == 0:
        return None
    out, seen = [], 0
    targets = [0.5, 0.99, 0.999]
    keys = sorted(hist)
    i = 0
    for q in targets:
        rank = q * total
        while i < len(keys) and seen + hist[keys[i]] < rank:
            seen += hist[keys[i]]
            i += 1
        out.append(min(keys[min(i, len(keys) - 1)] + 1, overflow_max))
    return [keys[0]] + out + [overflow_max]


def run_cyclictest(seconds, period_us, priority, cpu):
    pin = ["-a", str(cpu)] if cpu >= 0 else []
    r = subprocess.run(["cyclictest", "-m", "-q", "-p", str(priority), "-i", str(period_us),
                        "-D", str(seconds), "-h", "20000"] + pin, capture_output=True, text=True)
    hist, mx = {}, 0.0
    for line in r.stdout.splitlines():
        m = re.match(r"^(\d+)\s+(\d+)$", line.strip())
        if m and int(m.group(2)):
            hist[int(m.group(1))] = int(m.group(2))
        m = re.match(r"# Max Latencies:\s+(\d+)", line)
        if m:
            mx = float(m.group(1))
    return percentiles_from_histogram(hist, mx), r


def run_bridge(args, seconds):
    # The emulator stands in for a PLC on another machine: keep it off the loop's CPU.
    others = [c for c in range(os.cpu_count()) if c != args.cpu] if args.cpu >= 0 else []
    pin = ["taskset", "-c", ",".join(map(str, others))] if others else []
    emulator = subprocess.Popen(pin + [args.emulator, "--port", "32001"],
                                stdout=subprocess.DEVNULL)
    bridge = subprocess.Popen([args.bridge, "--config", args.config, "--plc-port", "32001",
                               "--local-port", "32002", "--priority", str(args.priority),
                               "--cpu", str(args.cpu)],
                              stdout=subprocess.PIPE, text=True)
    time.sleep(seconds)
    bridge.send_signal(signal.SIGTERM)
    out, _ = bridge.communicate(timeout=10)
    emulator.send_signal(signal.SIGTERM)
    emulator.wait(timeout=5)
    line = [l for l in out.splitlines() if "stopped:" in l]
    rt = [l for l in out.splitlines() if "real-time:" in l]
    if not line:
        sys.exit("bridge_timing: plc_bridge printed no final status:\n" + out)
    m = re.search(r"misses (\d+); lateness us p50 (\S+) p99 (\S+) p99.9 (\S+) max (\S+)", line[0])
    sent = re.search(r"sent (\d+)", line[0])
    p = [0.0] + [float(m.group(i)) for i in range(2, 6)]
    return p, int(m.group(1)), int(sent.group(1)), (rt[0] if rt else "")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bridge", required=True)
    ap.add_argument("--emulator", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--seconds", type=int, default=15, help="per program and phase")
    ap.add_argument("--slices", type=int, default=3, help="alternations per phase")
    ap.add_argument("--priority", type=int, default=80)
    ap.add_argument("--cpu", type=int, default=os.cpu_count() - 1,
                    help="CPU for the loop and for cyclictest (-1: no pinning)")
    netns.enter()
    args = ap.parse_args()
    period_us = 4000
    slice_s = max(1, round(args.seconds / args.slices))
    rows = []
    for phase in ("idle", "load"):
        stress = None
        if phase == "load":
            stress = subprocess.Popen(["stress-ng", "--cpu", str(os.cpu_count()), "--timeout",
                                       str(2 * args.slices * slice_s + 30), "--quiet"])
            time.sleep(1)
        bridge_slices, cyc_slices, misses, sent, rt = [], [], 0, 0, ""
        for k in range(args.slices):
            print(f"[{phase}] slice {k + 1}/{args.slices}: plc_bridge, then cyclictest, "
                  f"{slice_s} s each ...", flush=True)
            b, m, n, rt = run_bridge(args, slice_s)
            bridge_slices.append(b)
            misses += m
            sent += n
            c, _ = run_cyclictest(slice_s, period_us, args.priority, args.cpu)
            if c:
                cyc_slices.append(c)
        if stress:
            stress.terminate()
            stress.wait()
        rows.append((phase, bridge_slices, misses, sent, cyc_slices))
        if rt:
            print("  " + rt.strip())
    print()
    where = f"CPU {args.cpu}" if args.cpu >= 0 else "no pinning"
    print(f"lateness against the {period_us / 1000:.0f} ms grid, SCHED_FIFO {args.priority}, "
          f"{where}, {args.slices} alternating slices of {slice_s} s [us]")
    print(f"  {'phase':<6}{'source':<12}{'p50':>8}{'p99':>8}{'p99.9':>9}{'max':>9}")
    median = lambda xs: sorted(xs)[len(xs) // 2]
    for phase, bs, misses, sent, cs in rows:
        for name, slices in (("plc_bridge", bs), ("cyclictest", cs)):
            for p in slices:
                print(f"  {phase:<6}{name:<12}{p[1]:>8.0f}{p[2]:>8.0f}{p[3]:>9.0f}{p[4]:>9.0f}")
        expected = len(bs) * slice_s * 1e6 / period_us
        b99, bmax = median([p[2] for p in bs]), max(p[4] for p in bs)
        print(f"  {phase:<6}bridge: median p99 {b99:.0f}, worst max {bmax:.0f}; {sent} frames "
              f"({sent / expected * 100:.1f}% of the grid), {misses} missed")
        if cs:
            c99, cmax = median([p[2] for p in cs]), max(p[4] for p in cs)
            ratio = b99 / max(c99, 1.0)
            verdict = "within" if ratio <= 1.5 else "beyond"
            print(f"  {phase:<6}cyclictest: median p99 {c99:.0f}, worst max {cmax:.0f}; "
                  f"ratio of median p99 {ratio:.2f} ({verdict} the 1.5x goal)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""make bench-stack: timing while the whole stack runs (sim.launch plc:=physics, private network
namespace, root): plc_bridge's wake-up lateness against cyclictest run beside it at the same
period and priority, physics_node's step lateness, the cmd_vel -> UDP command frame latency,
and the CPU use of every process of the stack.

The latency: each cmd_vel turns the platform at a rate no other message has (steps of 1e-4
rad/s, far within the acceleration limit, as make bench-ros does), and a packet socket on the
loopback sees the command frames with the kernel's stamps (CLOCK_REALTIME, as the publish time);
the frame that carries a message is the first with its platform rate. The bridge sends the
newest command once per 4 ms period, so the median cannot be below 2 ms.
"""
import argparse
import os
import random
import socket
import struct
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, os.pardir, "e2e"))  # netns, with the e2e harness

import bench_physics  # noqa: E402
import bridge_timing  # noqa: E402
import netns  # noqa: E402
from bench_common import cpu_seconds, frame_latencies  # noqa: E402

PROGRAMS = ("physics_node", "plc_bridge", "drive_node", "planner_node", "markers_node",
            "robot_state_publisher")
ETH_P_IP = 0x0800
SO_TIMESTAMPNS = 35
PACKET_HOST = 0
# A command frame of docs/plc_protocol.md, version 3 (as scripts/plc_golden_frames.py packs it):
# magic, version, length, session, sequence, timestamp, flags, timeout, the echoes, the three
# axis rates, then the CRC.
COMMAND = "<4sHHIIQIIII3d"
COMMAND_SIZE = struct.calcsize(COMMAND) + 4  # 68
PLATFORM_AT = struct.calcsize(COMMAND[:-2] + "2d")  # velocity[2]


class FrameSniffer:
    """Command frames to the PLC's port on the loopback: (kernel time [ns], platform rate)."""

    def __init__(self, port):
        self.port = port
        self.frames = []
        self.other_sizes = set()  # of frames with the command's magic but not its size
        self.sock = socket.socket(socket.AF_PACKET, socket.SOCK_DGRAM, socket.htons(ETH_P_IP))
        self.sock.bind(("lo", 0))
        self.sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        self.sock.settimeout(0.2)
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.done.is_set():
            try:
                data, anc, _, addr = self.sock.recvmsg(2048, 64)
            except socket.timeout:
                continue
            if addr[2] != PACKET_HOST or len(data) < 28 or data[9] != 17:
                continue  # each loopback packet is seen outgoing too; UDP only
            ihl = (data[0] & 0x0F) * 4
            if struct.unpack_from(">H", data, ihl + 2)[0] != self.port:
                continue
            payload = data[ihl + 8:]
            if payload[:4] != b"ODDC":
                continue
            if len(payload) != COMMAND_SIZE:
                self.other_sizes.add(len(payload))
                continue
            stamp = next((struct.unpack("<qq", d[:16]) for lvl, typ, d in anc
                          if lvl == socket.SOL_SOCKET and typ == SO_TIMESTAMPNS), None)
            if stamp:
                platform = struct.unpack_from("<d", payload, PLATFORM_AT)[0]
                self.frames.append((stamp[0] * 1_000_000_000 + stamp[1], platform))

    def stop(self):
        self.done.set()
        self.thread.join()
        self.sock.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=20.0, help="cmd_vel messages per second")
    netns.enter()
    args = ap.parse_args()
    import stack
    from live import Live

    out = tempfile.mkdtemp(prefix="odd_bench_stack_")
    master = stack.Master(11361, out)
    run = stack.Stack("bench_stack", out, params="moby", record=False)
    try:
        live = Live()
        run.start()
        live.wait_ready()
        pids = {n: run.pid(n) for n in PROGRAMS}
        sniffer = FrameSniffer(30001)
        cyclic = {}
        th = threading.Thread(target=lambda: cyclic.update(
            r=bridge_timing.run_cyclictest(int(args.seconds), 4000, 80, -1)[0]), daemon=True)
        print(f"bench-stack: {args.seconds:.0f} s of cmd_vel at {args.rate:.0f} Hz through the "
              "whole stack, cyclictest beside it (4 ms, SCHED_FIFO 80)", flush=True)
        c0, w0 = {n: cpu_seconds(p) for n, p in pids.items()}, time.monotonic()
        th.start()
        sent, k, next_t = [], 0, time.monotonic()
        next_line = w0 + 15
        while time.monotonic() - w0 < args.seconds:
            k += 1
            wz = 0.1 + 1e-4 * (k % 200)  # distinct from its neighbours
            t_pub = time.time_ns()
            live.cmd.publish(live_twist(wz))
            if k > args.rate:  # after the first second's ramp to the rate
                sent.append((t_pub, wz))
            next_t += 1.0 / args.rate + random.uniform(0.0, 0.004)  # random phase to the grid
            time.sleep(max(0.0, next_t - time.monotonic()))
            if time.monotonic() >= next_line:
                print(f"  ... {time.monotonic() - w0:.0f} of {args.seconds:.0f} s", flush=True)
                next_line += 15
        wall = time.monotonic() - w0
        cpu = {n: (cpu_seconds(p) - c0[n]) / wall for n, p in pids.items()}
        th.join()
        sniffer.stop()
    finally:
        run.stop()
        master.stop()
    lat = frame_latencies(sent, sniffer.frames)
    if len(lat) < 0.9 * len(sent):
        sizes = (f"; command frames of {sorted(sniffer.other_sizes)} bytes seen, not "
                 f"{COMMAND_SIZE} (another protocol version?)" if sniffer.other_sizes else "")
        sys.exit(f"bench-stack: only {len(lat)} of {len(sent)} commands found in the frames"
                 + sizes)
    phys, bridge = bench_physics.summaries(run.log_text("sim"))
    c = cyclic.get("r")
    print(f"  cmd_vel -> UDP frame: {len(lat)} commands, median {lat[len(lat) // 2]:.2f} ms, "
          f"p99 {lat[int(0.99 * (len(lat) - 1))]:.2f} ms, max {lat[-1]:.2f} ms")
    print(f"  plc_bridge lateness: p50 {bridge[1]} us, p99 {bridge[2]} us, max {bridge[4]} us; "
          + (f"cyclictest beside it: p50 {c[1]:.0f} us, p99 {c[2]:.0f} us, max {c[4]:.0f} us "
             f"(ratio of the p99s {float(bridge[2]) / c[2]:.2f})" if c else "no cyclictest figures"))
    print(f"  physics_node step lateness: p50 {phys[2]} us, p99 {phys[3]} us, max {phys[5]} us; "
          f"step time p50 {phys[6]} us; overruns {phys[9]} ({phys[10]} per minute)")
    print("  CPU, % of one core: " + ", ".join(f"{n} {100 * v:.1f}" for n, v in cpu.items()))


def live_twist(wz):
    from geometry_msgs.msg import Twist
    m = Twist()
    m.angular.z = wz
    return m


if __name__ == "__main__":
    main()

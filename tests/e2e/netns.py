"""A private network namespace for the benchmark drivers (docs/design.md#environment): the script
re-executes itself under `unshare -n` (root), then brings up a multicast-capable loopback for
LCM, so that no traffic leaves the machine."""
import os
import subprocess
import sys

INNER = "--inner"


def enter():
    """Call first in main(): in the outer process it does not return."""
    if INNER not in sys.argv:
        os.execvp("unshare", ["unshare", "-n", sys.executable] + sys.argv + [INNER])
    sys.argv.remove(INNER)
    subprocess.run("ip link set lo up && ip link set lo multicast on && "
                   "ip route add 224.0.0.0/4 dev lo", shell=True, check=True)

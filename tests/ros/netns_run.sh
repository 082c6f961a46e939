#!/bin/sh
# netns_run.sh CMD [ARGS...]: runs CMD in a private network namespace with only the loopback up
# (multicast on, for LCM), so that no test traffic leaves it (docs/design.md#environment). Every ROS
# node then advertises localhost, and `#!/usr/bin/env python3` tools (rostest's hztest) get
# Debian's python3 rather than another one on the PATH.
export PYENV_VERSION=system ROS_HOSTNAME=localhost
exec unshare -n -- sh -c 'ip link set lo up && ip link set lo multicast on &&
  ip route add 224.0.0.0/4 dev lo && exec "$@"' netns_run "$@"

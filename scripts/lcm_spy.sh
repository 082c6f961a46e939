#!/usr/bin/env bash
# Starts lcm-spy with this package's LCM types, so that it decodes ODD_AXIS_COMMAND,
# ODD_AXIS_FEEDBACK and ODD_BRIDGE_STATUS. Extra arguments go to lcm-spy (e.g. --lcm-url=...).
# Debian's lcm-spy wrapper passes -Xincgc, which current JVMs refuse, so this starts the same
# class itself. The jar is built by `make build` (or found with ODD_LCM_JAR).
set -euo pipefail
here=$(cd -P "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)  # the root, also when run from a workspace
jar=${ODD_LCM_JAR:-}
for candidate in "$here/build/.catkin_ws/devel/share/offset_diff_drive/java/odd_lcm_types.jar" \
                 "$here/build/.colcon/install/share/offset_diff_drive/java/odd_lcm_types.jar"; do
  [[ -z $jar && -f $candidate ]] && jar=$candidate
done
[[ -n $jar && -f $jar ]] || { echo "lcm_spy: no odd_lcm_types.jar: run 'make build' first" >&2; exit 1; }
classpath="/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:$jar"
export CLASSPATH="$classpath"  # lcm-spy looks for type jars on CLASSPATH
exec java -Djava.net.preferIPv4Stack=true -Xmx128m -cp "$classpath" lcm.spy.Spy "$@"

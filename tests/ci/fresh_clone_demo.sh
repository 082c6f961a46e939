#!/usr/bin/env bash
# The README's second command as a new user types it, the way it broke once (issue 14: the bags
# were named relative to a folder the nodes did not run in): a fresh clone of HEAD in a temporary
# folder, `make demo` there with a relative build folder (E2E_ARGS, default --short: CI's set).
# Then checks that it left its results (summaries, bags, LCM logs, plots, RViz pictures) under
# the build folder and wrote nothing outside it, in the tree or in the home folder, but ROS's
# logs in ~/.ros/log.
# usage: tests/ci/fresh_clone_demo.sh   (root: make demo installs packages and uses namespaces)
set -euo pipefail
src=$(git -C "$(dirname "${BASH_SOURCE[0]}")" rev-parse --show-toplevel)
tmp=$(mktemp -d /tmp/odd_fresh_clone.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
clone=$tmp/offset_diff_drive
git clone -q "$src" "$clone"
marker=$tmp/started
touch "$marker"
sleep 1  # find -newer compares whole seconds on some file systems

fail() { echo "fresh_clone_demo: FAILED: $*" >&2; exit 1; }
# The compiler's results of this checkout's build serve the clone's (the Makefile's ccache); the
# paths the clone's build hands around are its own either way.
export CCACHE_DIR=${CCACHE_DIR:-$src/build/.cache/ccache}
cd "$clone"
make demo BUILD=out E2E_ARGS="${E2E_ARGS:---short}" || fail "make demo exited $?"

# Its results, where the README says they are.
for f in out/demo/summary.json out/demo/reversal_dynamics.png out/e2e/summary.json; do
  [[ -s $f ]] || fail "$f is missing or empty"
done
for kind in bag lcmlog png json; do
  n=$(find out/e2e -maxdepth 1 -name "*.$kind" | wc -l)
  ((n > 0)) || fail "no .$kind file in out/e2e"
done

# Nothing written to the tree but the build folder ...
stray=$(git status --porcelain --ignored | grep -vE '^(!!|\?\?) out/$' || true)
[[ -z $stray ]] || fail "files written in the tree outside out/: $stray"
# ... nor in the home folder but ROS's logs (the harness keeps even those in out/e2e/ros_home).
outside=$(find "$HOME" \( -path "$HOME/.ros/log" -o -path "$tmp" -o -path "$CCACHE_DIR" \) -prune \
  -o -type f -newer "$marker" -print 2>/dev/null | head -n 20)
[[ -z $outside ]] || fail "files written outside the build folder: $(echo $outside)"
echo "fresh_clone_demo: make demo in a fresh clone with BUILD=out passed; results in out/"

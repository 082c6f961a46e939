# offset_diff_drive: the two commands a new user types are `make test` and `make demo`.
# Everything is built under build/ (git-ignored); the source tree is never written to. The
# workspaces are hidden folders (build/.catkin_ws, ...). In the catkin ones,
# src/offset_diff_drive is a folder of links to the root's entries (all but build/), remade on
# every build: one link to the root would put the workspace inside its own package, and
# rosrun's `find -L` over the package then warns of a file system loop on every call.
# build/bin and build/setup.bash point into the catkin workspace.
#
# Every path this file hands to another program is absolute: BUILD, DEMO_OUT and E2E_OUT may be
# given relative (to this folder) or absolute, and are resolved here, where they are made. The
# programs that receive a path resolve it against their own working directory too; roslaunch
# starts its nodes in ROS_HOME, so a relative path that reached a node would name another folder.

BUILD      ?= build
override BUILD := $(abspath $(BUILD))
WS         := $(BUILD)/.catkin_ws
COLCON     := $(BUILD)/.colcon
JOBS       ?= $(shell nproc)
PY         := /usr/bin/python3
CMAKE_ARGS := -DPYTHON_EXECUTABLE=$(PY) -DPython3_EXECUTABLE=$(PY) -DCMAKE_BUILD_TYPE=Release
DEVEL      := $(WS)/devel/lib/offset_diff_drive
DEMO_OUT   ?= $(BUILD)/demo
override DEMO_OUT := $(abspath $(DEMO_OUT))
E2E_OUT    ?= $(BUILD)/e2e
override E2E_OUT := $(abspath $(E2E_OUT))
E2E_ARGS   ?=
# What the programs write stays under BUILD: Python's byte code would go into the tree and
# matplotlib's font cache into the home folder.
export PYTHONPYCACHEPREFIX := $(BUILD)/.cache/python
export MPLCONFIGDIR := $(BUILD)/.cache/matplotlib
# The compiler runs through ccache, its cache in BUILD unless CCACHE_DIR names another (CI's fresh
# clone shares the first build's). Paths under this folder are hashed relative to the compiler's
# working folder (CCACHE_BASEDIR): the catkin and colcon workspaces and another clone, laid out
# alike, then hit the same entries. Only the speed of a rebuild changes.
export CCACHE_DIR ?= $(BUILD)/.cache/ccache
export CCACHE_BASEDIR := $(CURDIR)
CMAKE_ARGS += -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache

.PHONY: all deps build test demo demo-ros bench bench-bridge bench-ros bench-physics bench-stack colcon-test sanitize fuzz format clean

all: build

deps:
	@scripts/install_deps.sh

# $(call link_package,DIR): DIR becomes a folder of absolute links to the root's entries.
# The build folder is left out (build/, or the top folder of BUILD when it is inside the tree).
BUILD_ENTRY := $(if $(filter $(CURDIR)/%,$(abspath $(BUILD))),$(firstword $(subst /, ,$(patsubst $(CURDIR)/%,%,$(abspath $(BUILD))))))
PACKAGE_ENTRIES = $(filter-out build $(BUILD_ENTRY),$(notdir $(wildcard $(CURDIR)/*)))
define link_package
	@if [ -L $(1) ]; then rm $(1); fi
	@mkdir -p $(1) && find $(1) -maxdepth 1 -type l -delete
	@for e in $(PACKAGE_ENTRIES); do ln -sfn $(CURDIR)/$$e $(1)/$$e; done
endef

build: deps
	@mkdir -p $(WS)/src $(WS)/devel/lib/python3/dist-packages
	$(call link_package,$(WS)/src/offset_diff_drive)
	@cd $(WS) && catkin_make $(CMAKE_ARGS) -j$(JOBS) > build.log 2>&1 \
	  || { tail -n 60 build.log; echo "build failed: full log in $(WS)/build.log"; exit 1; }
	@grep -E "warning:" $(WS)/build.log | sort -u | head -n 20 || true
	@ln -sfn .catkin_ws/devel/lib/offset_diff_drive $(BUILD)/bin
	@echo 'source "$$(dirname "$${BASH_SOURCE[0]}")/.catkin_ws/devel/setup.bash"' > $(BUILD)/setup.bash
	@echo "built in $(WS): programs in $(BUILD)/bin, 'source $(BUILD)/setup.bash' for rosrun and roslaunch"

# Runs every test through catkin and reports one closing line; non-zero on any failure. The
# tests are built in parallel and run one at a time: the cross-process ones keep the timing of
# a real-time link, which they would not with another test on the second core.
test: build
	@rm -rf $(WS)/build/test_results
	@cd $(WS) && { catkin_make tests $(CMAKE_ARGS) -j$(JOBS) && catkin_make run_tests $(CMAKE_ARGS) -j1; } \
	  > run_tests.log 2>&1 \
	  || { tail -n 60 run_tests.log; echo "run_tests failed: log in $(WS)/run_tests.log"; exit 1; }
	@$(PY) scripts/test_summary.py $(WS)/build/test_results $(WS)/run_tests.log

# The tests again with AddressSanitizer and UndefinedBehaviorSanitizer, in their own tree: all but
# the closed loop's (e2e), or with SANITIZE_SCOPE=gtests the gtests only: the unit tests, the
# link's cross-process test with plc_bridge and plc_emulator sanitized, and oddrive's.
SANITIZE_SCOPE ?= all
SAN := $(BUILD)/.sanitize_ws
SAN_ARGS = $(CMAKE_ARGS) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DODD_SANITIZE=ON \
  -DODD_GTESTS_ONLY=$(if $(filter gtests,$(SANITIZE_SCOPE)),ON,OFF)
SAN_TARGETS = $(if $(filter gtests,$(SANITIZE_SCOPE)),tests,all tests)
sanitize: deps
	@case "$(SANITIZE_SCOPE)" in all|gtests) ;; *) echo "sanitize: SANITIZE_SCOPE is all or gtests, not '$(SANITIZE_SCOPE)'"; exit 2;; esac
	@mkdir -p $(SAN)/src $(SAN)/devel/lib/python3/dist-packages
	$(call link_package,$(SAN)/src/offset_diff_drive)
	@rm -rf $(SAN)/build/test_results
	@cd $(SAN) && { catkin_make $(SAN_TARGETS) $(SAN_ARGS) -j$(JOBS) && catkin_make run_tests $(SAN_ARGS) -j1; } \
	  > run_tests.log 2>&1 || { tail -n 60 run_tests.log; exit 1; }
	@$(PY) scripts/test_summary.py $(SAN)/build/test_results $(SAN)/run_tests.log

# Builds and tests once more through colcon (the other way users build).
# It builds from a folder of links like catkin's (at the same depth), so that ccache's entries
# of the catkin build serve it too. COLCON_CTEST_ARGS goes to ctest (.ci/run leaves out three
# long runs that make test has just made: see there).
COLCON_CTEST_ARGS ?=
colcon-test: deps
	@mkdir -p $(COLCON)/src
	$(call link_package,$(COLCON)/src/offset_diff_drive)
	@cache=$(COLCON)/build/offset_diff_drive/CMakeCache.txt; \
	if [ -f $$cache ] && ! grep -qx "CMAKE_HOME_DIRECTORY:INTERNAL=$(COLCON)/src/offset_diff_drive" $$cache; then \
	  echo "colcon-test: $(COLCON)/build was made from another source folder: building anew"; \
	  rm -rf $(COLCON)/build $(COLCON)/install; fi
	@colcon --log-base $(COLCON)/log build --base-paths $(COLCON)/src --build-base $(COLCON)/build \
	  --install-base $(COLCON)/install --cmake-args $(CMAKE_ARGS) > $(COLCON)/build.log 2>&1 \
	  || { tail -n 60 $(COLCON)/build.log; exit 1; }
	@rm -rf $(COLCON)/build/offset_diff_drive/test_results
	@colcon --log-base $(COLCON)/log test --base-paths $(COLCON)/src --build-base $(COLCON)/build \
	  --install-base $(COLCON)/install --event-handlers console_direct- \
	  $(if $(strip $(COLCON_CTEST_ARGS)),--ctest-args $(COLCON_CTEST_ARGS)) > $(COLCON)/test.log 2>&1 || true
	@colcon --log-base $(COLCON)/log test-result --test-result-base $(COLCON)/build --verbose
	@$(PY) scripts/test_summary.py $(COLCON)/build/offset_diff_drive/test_results $(COLCON)/test.log

# The scenarios through the runner, then the whole stack closed loop (demo-ros). E2E_ARGS goes to
# tests/e2e/run.py: `make demo E2E_ARGS=--short` is CI's shorter set (docs/e2e.md).
demo: build
	@$(PY) scripts/demo.py --oddrive $(DEVEL)/oddrive --scenarios config/scenarios \
	  --out $(DEMO_OUT) || { echo "$(DEMO_FAILED) 1 of 2, $(DEMO_STEP1)"; exit 1; }
	@$(MAKE) --no-print-directory demo-ros || { echo "$(DEMO_FAILED) 2 of 2, $(DEMO_STEP2)"; exit 1; }
	@echo "make demo: done. The scenarios in $(DEMO_OUT) (summary: $(DEMO_OUT)/summary.json);"
	@echo "make demo: the closed loop in $(E2E_OUT) (summary: $(E2E_OUT)/summary.json)"
DEMO_FAILED := make demo: failed in step
DEMO_STEP1 := the scenarios through oddrive (scripts/demo.py, its messages above)
DEMO_STEP2 = the stack closed loop (tests/e2e/run.py, each run's logs in $(E2E_OUT))

# The paper's experiments and the fault drills through sim.launch plc:=physics in a private
# network namespace (root), with bags, LCM logs, plots and RViz pictures in $(E2E_OUT).
demo-ros: build
	@bash -c 'source $(BUILD)/setup.bash && $(PY) tests/e2e/run.py --render \
	  --oddrive $(DEVEL)/oddrive --out $(E2E_OUT) $(E2E_ARGS)'

bench: build
	@$(DEVEL)/bench_core --benchmark_counters_tabular=true

# cmd_vel -> UDP frame latency and drive_node's CPU use, sim.launch in a private namespace (root),
# the dynamic limiter off, then on.
BENCH_ROS_SECONDS ?= 60
bench-ros: build
	@bash -c 'source $(BUILD)/setup.bash && $(PY) tests/benchmarks/bench_ros.py --seconds $(BENCH_ROS_SECONDS) \
	  && $(PY) tests/benchmarks/bench_ros.py --seconds $(BENCH_ROS_SECONDS) --dynamic-limits'

# physics_node paced at 1 kHz beside plc_bridge (sim.launch plc:=physics, private namespace, root).
bench-physics: build
	@bash -c 'source $(BUILD)/setup.bash && $(PY) tests/benchmarks/bench_physics.py --seconds $(BENCH_ROS_SECONDS)'

# The whole stack's timing (sim.launch plc:=physics, private namespace, root): the bridge against
# cyclictest beside it, physics_node's steps, cmd_vel -> UDP frame, every process's CPU.
bench-stack: build
	@bash -c 'source $(BUILD)/setup.bash && $(PY) tests/benchmarks/bench_stack.py --seconds $(BENCH_ROS_SECONDS)'

# Timing of the bridge's loop against cyclictest, idle and under stress-ng (needs root).
BENCH_SECONDS ?= 15
bench-bridge: build
	@$(PY) tests/benchmarks/bridge_timing.py --bridge $(DEVEL)/plc_bridge --emulator $(DEVEL)/plc_emulator \
	  --config config/bridge.yaml --seconds $(BENCH_SECONDS)

# libFuzzer over the PLC frame decoders and the link's rules with clang (FUZZ_SECONDS, default 60).
FUZZ_SECONDS ?= 60
FUZZ_BIN     := $(BUILD)/fuzz/fuzz_plc_decode
# The link library and the config library it uses, whole: a layer is its folder (docs/design.md#layout).
FUZZ_SOURCES := $(wildcard src/link/*.cpp src/config/*.cpp)
fuzz:
	@scripts/install_deps.sh clang libclang-rt-14-dev
	@mkdir -p $(BUILD)/fuzz/corpus
	@clang++ -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -Iinclude \
	  tests/fuzz/fuzz_plc_decode.cpp $(FUZZ_SOURCES) -lyaml-cpp -o $(FUZZ_BIN)
	@cp -n tests/fuzz/corpus/* $(BUILD)/fuzz/corpus/ 2>/dev/null || true
	@$(FUZZ_BIN) -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 $(BUILD)/fuzz/corpus 2>&1 \
	  | grep -E "^(stat::number_of_executed_units|stat::peak_rss|Done|==.*ERROR)|INFO: -max_total" || true

# Formats the tree with the committed .clang-format (Debian's clang-format).
format:
	@command -v clang-format >/dev/null || { echo "format: apt-get install clang-format"; exit 1; }
	@clang-format -i $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf $(BUILD)

cmake_minimum_required(VERSION 3.16)
project(offset_diff_drive LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)
# make sanitize: every target with AddressSanitizer and UndefinedBehaviorSanitizer.
option(ODD_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(ODD_GTESTS_ONLY "Register only the gtests, not the ROS nodes' tests" OFF)
# UBSan's vptr check is off: it breaks LCM 1.3.1's header-only C++ wrapper (its message callback
# fails even in a minimal subscriber that works without the check; ASan alone is fine).
if(ODD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
endif()

# Under colcon the package is the top-level project: make the devel python folder before catkin
# snapshots the environment, or its cached setup would clear PYTHONPATH for the tests.
if(NOT DEFINED CATKIN_DEVEL_PREFIX)
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/devel/lib/python3/dist-packages)
endif()
set(ODD_ROS_COMPONENTS roscpp std_msgs std_srvs geometry_msgs nav_msgs sensor_msgs
  visualization_msgs diagnostic_msgs diagnostic_updater dynamic_reconfigure tf2_ros rosbag
  actionlib actionlib_msgs move_base_msgs tf2_geometry_msgs)
find_package(catkin REQUIRED COMPONENTS ${ODD_ROS_COMPONENTS} message_generation)
find_package(urdfdom REQUIRED)  # urdf::parseURDF in the tests (not catkin's urdf: ament-based here)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)  # Debian's LCM has no CMake config
find_package(Threads REQUIRED)
find_program(LCM_GEN lcm-gen REQUIRED)
find_program(JAVAC javac REQUIRED)
find_program(JAR jar REQUIRED)

add_message_files(FILES ChassisState.msg Setpoint.msg PlannerStatus.msg WheelContact.msg Contacts.msg)
add_service_files(FILES SetOdometry.srv ApplyForce.srv ResetPose.srv AddFrictionPatch.srv
  SetPayload.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
generate_dynamic_reconfigure_options(cfg/Drive.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_config ${PROJECT_NAME}_core ${PROJECT_NAME}_drive ${PROJECT_NAME}_link ${PROJECT_NAME}_physics
    ${PROJECT_NAME}_settings
  CATKIN_DEPENDS message_runtime ${ODD_ROS_COMPONENTS}
)

# The tree whose files the programs and tests read at run time (config/, docs/), links resolved:
# the Makefile's catkin and colcon workspaces build from folders of links to it, and a path that
# is the same in both lets ccache's entries of one serve the other.
get_filename_component(ODD_TREE ${CMAKE_CURRENT_SOURCE_DIR}/package.xml REALPATH)
get_filename_component(ODD_TREE ${ODD_TREE} DIRECTORY)

# ---------------------------------------------------------------------------------------------
# The layers and their allowed arrows (cmake/check_layers.cmake), checked on every build before
# any library compiles: a lower layer including a higher one fails the build. The libraries'
# link lines are the same arrows.
add_custom_target(${PROJECT_NAME}_layers ALL
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "Checking the layers' includes (cmake/check_layers.cmake)" VERBATIM)

# ---------------------------------------------------------------------------------------------
# The configuration schema (src/config): each key's type, unit, range and default, and the one
# loader for YAML files, ROS parameters and flags. No ROS, no LCM.
add_library(${PROJECT_NAME}_config src/config/schema.cpp)
target_include_directories(${PROJECT_NAME}_config PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(${PROJECT_NAME}_config PUBLIC yaml-cpp)
set_target_properties(${PROJECT_NAME}_config PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_dependencies(${PROJECT_NAME}_config ${PROJECT_NAME}_layers)

# ---------------------------------------------------------------------------------------------
# Core library: all of the robot's mathematics and the scenario runner (src/core), no ROS and no
# LCM.
add_library(${PROJECT_NAME}_core
  src/core/yaml_util.cpp
  src/core/params.cpp
  src/core/kinematics.cpp
  src/core/regions.cpp
  src/core/compensation.cpp
  src/core/path.cpp
  src/core/speed_profile.cpp
  src/core/strategies.cpp
  src/core/stability.cpp
  src/core/dynamics.cpp
  src/core/demand.cpp
  src/core/path_dynamics.cpp
  src/core/scenario.cpp
  src/core/simulation.cpp
  src/core/output.cpp
  src/core/axis_loops.cpp
  src/core/physics_settings.cpp
  src/core/settings_schema.cpp
  src/core/robot_description.cpp
  src/core/markers.cpp
  src/core/planner.cpp
)
target_include_directories(${PROJECT_NAME}_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(${PROJECT_NAME}_core PUBLIC Eigen3::Eigen ${PROJECT_NAME}_config
  PRIVATE nlohmann_json::nlohmann_json)
set_target_properties(${PROJECT_NAME}_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The drive library: drive_node's ROS-free logic (src/drive) on the core.
add_library(${PROJECT_NAME}_drive
  src/drive/command_mux.cpp
  src/drive/axis_limiter.cpp
  src/drive/dynamic_limiter.cpp
  src/drive/odometry.cpp
  src/drive/drive_controller.cpp
  src/drive/feedback_pacing.cpp
)
target_link_libraries(${PROJECT_NAME}_drive PUBLIC ${PROJECT_NAME}_core)
set_target_properties(${PROJECT_NAME}_drive PROPERTIES POSITION_INDEPENDENT_CODE ON)
# A scenario names its parameter set ("params: otbot1"): the package's own sets are found
# wherever the scenario file is.
set_source_files_properties(src/core/scenario.cpp PROPERTIES
  COMPILE_DEFINITIONS ODD_PARAMS_DIR="${ODD_TREE}/config/params")

# The link library: the PLC protocol's codec, the bridge's state machine and real-time loop,
# its settings, the lock-free hand-overs, the timing statistics and LCM's udpm wire format. No
# sockets, threads, ROS or LCM.
add_library(${PROJECT_NAME}_link
  src/link/plc_protocol.cpp
  src/link/lcm_udpm.cpp
  src/link/timing_stats.cpp
  src/link/bridge.cpp
  src/link/bridge_settings.cpp
  src/link/plc_side.cpp
  src/link/reply_faults.cpp
  src/link/emulated_plc.cpp
)
target_include_directories(${PROJECT_NAME}_link PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(${PROJECT_NAME}_link PUBLIC ${PROJECT_NAME}_config)
set_target_properties(${PROJECT_NAME}_link PROPERTIES POSITION_INDEPENDENT_CODE ON)

# What the processes share with the operating system (src/common): the clocks, UDP sockets that
# close themselves, the real clock and link the loops run on, the real-time thread set-up, the
# LCM receive without LCM's thread.
add_library(${PROJECT_NAME}_common src/common/realtime.cpp src/common/lcm_receiver.cpp)
target_link_libraries(${PROJECT_NAME}_common PUBLIC ${PROJECT_NAME}_link Threads::Threads)
set_target_properties(${PROJECT_NAME}_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The physics stand-in (src/physics): the robot in ODE (the only code that includes ode/) and the
# PLC in front of it.
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)  # Debian's libode-dev: 0.16, double precision
add_library(${PROJECT_NAME}_physics
  src/physics/ode_robot.cpp
  src/physics/ode_plant.cpp
  src/physics/plc_standin.cpp
  src/physics/standin_loop.cpp
)
target_include_directories(${PROJECT_NAME}_physics PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(${PROJECT_NAME}_physics PUBLIC ${PROJECT_NAME}_core ${PROJECT_NAME}_link
  PRIVATE PkgConfig::ODE)
set_target_properties(${PROJECT_NAME}_physics PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ---------------------------------------------------------------------------------------------
# The nodes' parameters (src/settings): one schema per node, ROS-free, so that gtest checks every
# key's range and the nodes only convert their parameter server into the schema's input.
add_library(${PROJECT_NAME}_settings src/settings/drive_node.cpp src/settings/other_nodes.cpp)
target_include_directories(${PROJECT_NAME}_settings PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(${PROJECT_NAME}_settings PUBLIC ${PROJECT_NAME}_drive ${PROJECT_NAME}_link
  ${PROJECT_NAME}_physics)
set_target_properties(${PROJECT_NAME}_settings PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ---------------------------------------------------------------------------------------------
# LCM types (lcm_types/*.lcm): C++ headers into the build tree, a jar for lcm-spy and Python
# modules (the package odd_lcm) in the devel space's Python path, for the e2e harness.
set(ODD_LCM_TYPES axis_command_t axis_feedback_t bridge_status_t)
set(ODD_LCM_GEN ${CMAKE_CURRENT_BINARY_DIR}/lcm_gen)
set(ODD_LCM_JAR ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}/java/odd_lcm_types.jar)
set(ODD_LCM_PY ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION})
set(odd_lcm_sources "")
set(odd_lcm_headers "")
set(odd_lcm_java "")
set(odd_lcm_python "")
foreach(t ${ODD_LCM_TYPES})
  list(APPEND odd_lcm_sources ${CMAKE_CURRENT_SOURCE_DIR}/lcm_types/${t}.lcm)
  list(APPEND odd_lcm_headers ${ODD_LCM_GEN}/odd_lcm/${t}.hpp)
  list(APPEND odd_lcm_java ${ODD_LCM_GEN}/java/odd_lcm/${t}.java)
  list(APPEND odd_lcm_python ${ODD_LCM_PY}/odd_lcm/${t}.py)
endforeach()
add_custom_command(
  OUTPUT ${odd_lcm_headers} ${odd_lcm_java} ${odd_lcm_python}
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${ODD_LCM_GEN} ${odd_lcm_sources}
  COMMAND ${LCM_GEN} --java --jpath ${ODD_LCM_GEN}/java ${odd_lcm_sources}
  COMMAND ${LCM_GEN} --python --ppath ${ODD_LCM_PY} ${odd_lcm_sources}
  DEPENDS ${odd_lcm_sources}
  COMMENT "lcm-gen: C++ and Java for the LCM types")
add_custom_command(
  OUTPUT ${ODD_LCM_JAR}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ODD_LCM_GEN}/classes ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}/java
  COMMAND ${JAVAC} -nowarn -source 8 -target 8 -cp /usr/share/java/lcm.jar -d ${ODD_LCM_GEN}/classes ${odd_lcm_java}
  COMMAND ${JAR} cf ${ODD_LCM_JAR} -C ${ODD_LCM_GEN}/classes .
  DEPENDS ${odd_lcm_java}
  COMMENT "javac: the LCM types jar for lcm-spy")
add_custom_target(odd_lcm_gen ALL DEPENDS ${odd_lcm_headers} ${ODD_LCM_JAR} ${odd_lcm_python})
add_library(odd_lcm INTERFACE)
add_dependencies(odd_lcm odd_lcm_gen)
target_include_directories(odd_lcm INTERFACE ${ODD_LCM_GEN})
target_link_libraries(odd_lcm INTERFACE PkgConfig::LCM)
install(FILES ${ODD_LCM_JAR} DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/java)

# ---------------------------------------------------------------------------------------------
# The oddrive command-line tool.
add_executable(oddrive src/programs/oddrive.cpp)
target_link_libraries(oddrive ${PROJECT_NAME}_settings CLI11::CLI11)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/package.xml ODD_PACKAGE_XML)
string(REGEX MATCH "<version>([^<]+)</version>" _ ${ODD_PACKAGE_XML})
target_compile_definitions(oddrive PRIVATE ODD_VERSION="${CMAKE_MATCH_1}")
set_target_properties(oddrive PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})

install(TARGETS oddrive RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---------------------------------------------------------------------------------------------
# The hardware link: plc_bridge (no ROS) and the PLC emulator used by the tests.
add_executable(plc_bridge src/programs/plc_bridge.cpp)
target_link_libraries(plc_bridge ${PROJECT_NAME}_common odd_lcm CLI11::CLI11)
add_executable(plc_emulator src/programs/plc_emulator.cpp)
target_link_libraries(plc_emulator ${PROJECT_NAME}_common CLI11::CLI11)
set_target_properties(plc_bridge plc_emulator PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS plc_bridge plc_emulator RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS ${PROJECT_NAME}_config ${PROJECT_NAME}_core ${PROJECT_NAME}_drive ${PROJECT_NAME}_link ${PROJECT_NAME}_common ${PROJECT_NAME}_physics
  ${PROJECT_NAME}_settings
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---------------------------------------------------------------------------------------------
# The ROS nodes (src/nodes): glue around the core; the only code that includes ros/.
foreach(n drive_node planner_node markers_node physics_node)
  add_executable(${n} src/nodes/${n}.cpp)
  target_include_directories(${n} PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(${n} ${PROJECT_NAME}_settings ${catkin_LIBRARIES})
  add_dependencies(${n} ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})
  set_target_properties(${n} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
target_link_libraries(drive_node ${PROJECT_NAME}_common odd_lcm Threads::Threads)
target_link_libraries(physics_node ${PROJECT_NAME}_physics ${PROJECT_NAME}_common)
install(TARGETS drive_node planner_node markers_node physics_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch_files DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(PROGRAMS scripts/robot_description DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/scripts)

# ---------------------------------------------------------------------------------------------
# Benchmarks (make bench), Google Benchmark from Debian.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(bench_core tests/benchmarks/bench_core.cpp)
  target_link_libraries(bench_core ${PROJECT_NAME}_drive ${PROJECT_NAME}_physics benchmark::benchmark)
  target_compile_definitions(bench_core PRIVATE ODD_SOURCE_DIR="${ODD_TREE}")
  set_target_properties(bench_core PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# ---------------------------------------------------------------------------------------------
# Tests (gtest through catkin, so that `catkin_make run_tests` and `colcon test` both run them).
if(CATKIN_ENABLE_TESTING)
  set(ODD_TEST_DEFS ODD_SOURCE_DIR="${ODD_TREE}")
  # One file per module: tests/test_<module>.cpp (test_references checks that each has one).
  foreach(t params yaml_util kinematics regions compensation stability dynamics demand axis_loops path
            path_dynamics
            speed_profile strategies planner scenario simulation physics_settings
            command_mux axis_limiter odometry dynamic_limiter drive_controller feedback_pacing
            robot_description
            markers plc_protocol lcm_udpm plc_side reply_faults emulated_plc bridge bridge_settings
            timing_stats cli output ode_robot plc_standin standin_loop settings references)
    catkin_add_gtest(test_${t} tests/test_${t}.cpp)
    target_link_libraries(test_${t} ${PROJECT_NAME}_core gtest_main)
    target_compile_definitions(test_${t} PRIVATE ${ODD_TEST_DEFS})
  endforeach()
  target_link_libraries(test_cli nlohmann_json::nlohmann_json)
  target_include_directories(test_robot_description PRIVATE ${urdfdom_INCLUDE_DIRS})
  target_link_libraries(test_robot_description ${urdfdom_LIBRARIES})
  target_link_libraries(test_plc_protocol ${PROJECT_NAME}_link)
  target_link_libraries(test_lcm_udpm ${PROJECT_NAME}_link)
  target_link_libraries(test_plc_side ${PROJECT_NAME}_link)
  foreach(t command_mux axis_limiter odometry drive_controller feedback_pacing)
    target_link_libraries(test_${t} ${PROJECT_NAME}_drive)
  endforeach()
  # (and the ODE robot: the payload's turn closed in the runner)
  target_link_libraries(test_dynamic_limiter ${PROJECT_NAME}_drive ${PROJECT_NAME}_physics)
  target_link_libraries(test_planner ${PROJECT_NAME}_drive)
  target_link_libraries(test_path_dynamics ${PROJECT_NAME}_drive)  # the limiter in the runner
  target_link_libraries(test_reply_faults ${PROJECT_NAME}_link)
  target_link_libraries(test_emulated_plc ${PROJECT_NAME}_link)
  target_link_libraries(test_bridge ${PROJECT_NAME}_link Threads::Threads)
  target_link_libraries(test_timing_stats ${PROJECT_NAME}_link)
  target_link_libraries(test_bridge_settings ${PROJECT_NAME}_link)
  target_link_libraries(test_settings ${PROJECT_NAME}_settings)
  # GCC 12 warns of std::vector's pointers "may be used uninitialized" in a value-initialised
  # PhysicsNode (`T t{}`) once inlined: a false positive of its middle end, not of this code.
  target_compile_options(test_settings PRIVATE -Wno-maybe-uninitialized)
  target_link_libraries(test_ode_robot ${PROJECT_NAME}_physics)
  target_link_libraries(test_plc_standin ${PROJECT_NAME}_physics)
  target_link_libraries(test_standin_loop ${PROJECT_NAME}_physics)
  catkin_add_gtest(test_realtime tests/test_realtime.cpp)
  target_link_libraries(test_realtime ${PROJECT_NAME}_common gtest_main)

  # Cross-process: its own main() moves into a private network namespace first.
  catkin_add_gtest(test_bridge_link tests/test_bridge_link.cpp)
  target_link_libraries(test_bridge_link gtest ${PROJECT_NAME}_link odd_lcm Threads::Threads)
  target_compile_definitions(test_bridge_link PRIVATE
    PLC_BRIDGE_BIN="$<TARGET_FILE:plc_bridge>" PLC_EMULATOR_BIN="$<TARGET_FILE:plc_emulator>"
    BRIDGE_CONFIG="${ODD_TREE}/config/bridge.yaml")
  add_dependencies(test_bridge_link plc_bridge plc_emulator)
  catkin_add_gtest(test_lcm_receiver tests/test_lcm_receiver.cpp)
  target_link_libraries(test_lcm_receiver gtest ${PROJECT_NAME}_common odd_lcm)
  target_compile_definitions(test_cli PRIVATE ODDRIVE_BIN="$<TARGET_FILE:oddrive>")
  add_dependencies(test_cli oddrive)

  # With ODD_GTESTS_ONLY (`make sanitize SANITIZE_SCOPE=gtests`) the tests stop here: the unit
  # tests, the link's cross-process test and oddrive's. What follows drives the ROS nodes, glue
  # whose logic the tests above cover.
  if(ODD_GTESTS_ONLY)
    return()
  endif()

  # rostests (tests/ros/): each in its own private network namespace (tests/ros/netns_run.sh),
  # registered like rostest's add_rostest() so that catkin_make run_tests and colcon test run
  # them (catkin runs every test command through a shell, so the wrapper is a plain prefix).
  find_package(rostest REQUIRED)
  function(odd_add_rostest file)
    cmake_parse_arguments(_rt "" "" "DEPENDENCIES" ${ARGN})
    get_filename_component(_name ${file} NAME_WE)
    set(_out "test_${_name}.xml")  # rostest writes rostest-${_out}
    set(cmd "${PROJECT_SOURCE_DIR}/tests/ros/netns_run.sh ${PYTHON_EXECUTABLE} /usr/bin/rostest --pkgdir=${PROJECT_SOURCE_DIR} --package=${PROJECT_NAME} --results-filename ${_out} --results-base-dir \"${CATKIN_TEST_RESULTS_DIR}\" ${PROJECT_SOURCE_DIR}/${file}")
    catkin_run_tests_target("rostest" "${_name}.test" "rostest-${_out}"
      COMMAND ${cmd} DEPENDENCIES ${_rt_DEPENDENCIES})
  endfunction()
  # A gtest node for a .test file, built into the devel space where rostest finds it.
  function(odd_add_rostest_gtest target)
    add_executable(${target} EXCLUDE_FROM_ALL ${ARGN})
    target_include_directories(${target} PRIVATE ${GTEST_INCLUDE_DIRS} ${catkin_INCLUDE_DIRS}
      ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    target_link_libraries(${target} ${GTEST_LIBRARIES} ${catkin_LIBRARIES} ${PROJECT_NAME}_core
      odd_lcm Threads::Threads)
    target_compile_definitions(${target} PRIVATE ${ODD_TEST_DEFS})
    add_dependencies(${target} ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})
    set_target_properties(${target} PROPERTIES
      RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
    add_dependencies(tests ${target})
  endfunction()
  set(ODD_STACK drive_node planner_node markers_node physics_node plc_bridge plc_emulator oddrive)
  odd_add_rostest_gtest(test_drive_node tests/ros/test_drive_node.cpp)
  target_compile_definitions(test_drive_node PRIVATE DRIVE_NODE_BIN="$<TARGET_FILE:drive_node>")
  odd_add_rostest(tests/ros/drive.test DEPENDENCIES test_drive_node ${ODD_STACK})
  odd_add_rostest_gtest(test_physics_node tests/ros/test_physics_node.cpp)
  target_link_libraries(test_physics_node ${PROJECT_NAME}_link)
  target_compile_definitions(test_physics_node PRIVATE PHYSICS_NODE_BIN="$<TARGET_FILE:physics_node>")
  odd_add_rostest(tests/ros/physics.test DEPENDENCIES test_physics_node ${ODD_STACK})
  odd_add_rostest_gtest(test_planner_node tests/ros/test_planner_node.cpp)
  odd_add_rostest(tests/ros/planner_a.test DEPENDENCIES test_planner_node ${ODD_STACK})
  odd_add_rostest(tests/ros/planner_b.test DEPENDENCIES test_planner_node ${ODD_STACK})
  # planner_node's move_base action, driven by actionlib's SimpleActionClient.
  odd_add_rostest_gtest(test_move_base tests/ros/test_move_base.cpp)
  odd_add_rostest(tests/ros/move_base.test DEPENDENCIES test_move_base ${ODD_STACK})
  # diff_drive_controller's own rostests ported onto drive_node.
  odd_add_rostest_gtest(test_diff_drive_port tests/ros/test_diff_drive_port.cpp)
  target_compile_definitions(test_diff_drive_port PRIVATE
    ODD_DEVEL_BIN="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}")
  odd_add_rostest(tests/ros/diff_drive_port.test DEPENDENCIES test_diff_drive_port ${ODD_STACK})
  # Every node refusing bad parameters, as a user sets them (its own roscore and namespace).
  odd_add_rostest_gtest(test_node_params tests/ros/test_node_params.cpp)
  target_compile_definitions(test_node_params PRIVATE
    ODD_DEVEL_BIN="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}")
  catkin_run_tests_target("gtest" "test_node_params" "gtest-test_node_params.xml"
    COMMAND "${PROJECT_SOURCE_DIR}/tests/ros/netns_run.sh $<TARGET_FILE:test_node_params> --gtest_output=xml:${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/gtest-test_node_params.xml"
    DEPENDENCIES test_node_params ${ODD_STACK})
  # The launch files end to end (its own roscore, in its own namespace).
  odd_add_rostest_gtest(test_replay tests/ros/test_replay.cpp)
  catkin_run_tests_target("gtest" "test_replay" "gtest-test_replay.xml"
    COMMAND "${PROJECT_SOURCE_DIR}/tests/ros/netns_run.sh $<TARGET_FILE:test_replay> --gtest_output=xml:${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/gtest-test_replay.xml"
    DEPENDENCIES test_replay ${ODD_STACK})
  # The whole stack end to end (tests/e2e/run.py --short: the reversal both ways closed loop, a
  # fault drill; it enters its own network namespace). The RViz pictures are make demo's (the
  # same short set renders there, and in CI's fresh clone), test_replay covers the replay. Left out of the
  # sanitizer build: its figures are of the closed loop's timing, which ASan's slowdown is not.
  # It runs in the build folder with its output folder given relative, as a user may give it: the
  # nodes run elsewhere (ROS_HOME), so a path the harness did not resolve would not reach them.
  if(NOT ODD_SANITIZE)
    catkin_run_tests_target("e2e" "e2e_short" "e2e-short.xml"
      COMMAND "${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/e2e/run.py --short --oddrive $<TARGET_FILE:oddrive> --out e2e_short --junit ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/e2e-short.xml"
      WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
      DEPENDENCIES ${ODD_STACK})
    # After the other tests, not beside them (should run_tests run with -j2): the closed loop
    # and RViz load both cores, and the timing-bound tests would pay for it. run_tests runs
    # catkin's hidden (underscore) targets, run_tests_<package> the others: both are ordered.
    foreach(_hidden "" "_")
      add_dependencies(${_hidden}run_tests_${PROJECT_NAME}_e2e_e2e_short
        ${_hidden}run_tests_${PROJECT_NAME}_gtest ${_hidden}run_tests_${PROJECT_NAME}_rostest)
    endforeach()
  endif()
endif()

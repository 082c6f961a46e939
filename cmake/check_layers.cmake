# The layers' allowed arrows, checked on every build (cmake -P, the target `layers` that each
# library depends on): a file of a layer may include the package's headers of the layers named
# here and no others, so that a lower layer including a higher one fails the build, naming the
# file, the line and the arrow. Run by hand: cmake -DROOT=<source dir> -P cmake/check_layers.cmake
#
#   config    the parameter schema                      -> (nothing of the package)
#   core      the robot's mathematics, the runner       -> config
#   drive     drive_node's logic                         -> core, config
#   link      the PLC protocol, the bridge, the PLC ends -> config
#   physics   the ODE stand-in                           -> core, config, link
#   settings  the nodes' parameter schemas               -> core, config, drive, link, physics
#   common    the processes' clock, sockets              -> link
# The processes (src/nodes, src/programs) may include every layer.
cmake_minimum_required(VERSION 3.16)
if(NOT ROOT)
  message(FATAL_ERROR "check_layers: pass -DROOT=<the package's source directory>")
endif()

# layer -> the folders of its files (relative to ROOT) and the layers it may include.
set(files_config "src/config/*.cpp;include/offset_diff_drive/config/*.h")
set(allowed_config "config")
set(files_core "src/core/*.cpp;src/core/*.h;include/offset_diff_drive/*.h")
set(allowed_core "core;config")
set(files_drive "src/drive/*.cpp;include/offset_diff_drive/drive/*.h")
set(allowed_drive "drive;core;config")
set(files_link "src/link/*.cpp;include/offset_diff_drive/link/*.h")
set(allowed_link "link;config")
set(files_physics "src/physics/*.cpp;include/offset_diff_drive/physics/*.h")
set(allowed_physics "physics;core;config;link")
set(files_settings "src/settings/*.cpp;include/offset_diff_drive/settings/*.h")
set(allowed_settings "settings;core;config;drive;link;physics")
set(files_common "src/common/*.h;src/common/*.cpp")
set(allowed_common "common;link")

set(errors "")
foreach(layer config core drive link physics settings common)
  set(globs "")
  foreach(g ${files_${layer}})
    list(APPEND globs "${ROOT}/${g}")
  endforeach()
  file(GLOB sources ${globs})
  foreach(f ${sources})
    file(STRINGS "${f}" lines REGEX "^#include \"")
    foreach(line ${lines})
      # "offset_diff_drive/<layer>/x.h" or a top-level "offset_diff_drive/x.h" (core); a
      # relative include ("../common/udp.h", "clock.h") names its folder or its own.
      set(target "")
      if(line MATCHES "^#include \"offset_diff_drive/([a-z_]+)/")
        set(target "${CMAKE_MATCH_1}")
      elseif(line MATCHES "^#include \"offset_diff_drive/[a-zA-Z_]+\\.h\"")
        set(target "core")
      elseif(line MATCHES "^#include \"\\.\\./([a-z_]+)/")
        set(target "${CMAKE_MATCH_1}")
      endif()
      # Generated message headers (offset_diff_drive/ChassisState.h) are the nodes' alone.
      if(line MATCHES "^#include \"offset_diff_drive/[A-Z]")
        set(target "ros messages")
      endif()
      if(target STREQUAL "")
        continue()
      endif()
      list(FIND allowed_${layer} "${target}" ok)
      if(ok EQUAL -1)
        file(RELATIVE_PATH rel "${ROOT}" "${f}")
        string(APPEND errors "\n  ${rel}: ${line}: ${layer} may not include ${target}")
      endif()
    endforeach()
  endforeach()
endforeach()
if(errors)
  message(FATAL_ERROR "check_layers: a lower layer includes a higher one (cmake/check_layers.cmake "
                      "lists the arrows):${errors}")
endif()

# The tests mirror the modules: each src/<layer>/<module>.cpp of a layer has tests/test_<module>.cpp,
# or is tested with another module, named here with its test file.
set(tested_with_src/core/settings_schema.cpp "tests/test_settings.cpp")  # the schemas side by side
set(tested_with_src/config/schema.cpp "tests/test_settings.cpp")  # on every key of every schema
set(tested_with_src/physics/ode_plant.cpp "tests/test_ode_robot.cpp")  # the robot as a Plant
set(tested_with_src/settings/drive_node.cpp "tests/test_settings.cpp")
set(tested_with_src/settings/other_nodes.cpp "tests/test_settings.cpp")
set(untested "")
foreach(layer config core drive link physics settings common)
  file(GLOB sources "${ROOT}/src/${layer}/*.cpp")
  foreach(f ${sources})
    file(RELATIVE_PATH rel "${ROOT}" "${f}")
    get_filename_component(module "${f}" NAME_WE)
    set(test "tests/test_${module}.cpp")
    if(DEFINED tested_with_${rel})
      set(test "${tested_with_${rel}}")
    endif()
    if(NOT EXISTS "${ROOT}/${test}")
      string(APPEND untested "\n  ${rel}: no ${test}")
    endif()
  endforeach()
endforeach()
if(untested)
  message(FATAL_ERROR "check_layers: a module without its test file (the tests mirror the "
                      "modules; cmake/check_layers.cmake names the exceptions):${untested}")
endif()

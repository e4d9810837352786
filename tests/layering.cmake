# SPEC invariant 1: inspect/ (the system under test) never sees ground truth. Run as the ctest
# `layering/inspect_isolated` and at configure time (tests/CMakeLists.txt).
#   cmake -DSOURCE_DIR=<repo> -P tests/layering.cmake
#
# A WHITELIST, not a blacklist (issue 25: `#include "./render/..."`, `"tools/..."` or a file read
# must not slip through): every #include in inspect/ names either
#   - a header of inspect/ itself, or one of the robot-side headers of sim/ and assets/ below, or
#   - a system / third-party header from the whitelist below (the standard library without file
#     streams, Eigen, OpenCV, PCL);
# and no inspect/ source reads files or the environment (fstream, fopen, getenv, std::filesystem).
# The object code is checked too: tests/layering_symbols.cmake (ctest `layering/inspect_symbols`)
# runs nm on the built library.
cmake_policy(SET CMP0057 NEW)  # IN_LIST
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "layering.cmake: pass -DSOURCE_DIR=<repo root>")
endif()
# What the robot has: its calibration and pointing model (sim), the catalog and CAD (assets),
# images, frames, errors, the deterministic RNG and the parallel loop.
set(_project_ok
  sim/camera.h sim/error.h sim/frames.h sim/image.h sim/parallel.h sim/pointing.h sim/ptz_camera.h sim/rng.h
  sim/scanner_rig.h
  assets/catalog.h assets/items.h assets/mesh.h assets/fuselage_shape.h)
set(_system_ok_regex
  "^(algorithm|array|atomic|cassert|cerrno|cfloat|chrono|climits|cmath|complex|cstddef|cstdint|cstdio|cstdlib|cstring|deque|exception|functional|initializer_list|iomanip|iterator|limits|list|map|memory|mutex|numeric|optional|queue|random|set|sstream|stack|stdexcept|string|string_view|thread|tuple|type_traits|unordered_map|unordered_set|utility|variant|vector)$|^Eigen/|^opencv2/|^pcl/")
set(_forbidden_code_regex "(std::)?(i|o)?fstream|fopen|freopen|getenv|secure_getenv|std::filesystem|<filesystem>|popen|system\\(")
string(REPLACE ";" ", " _project_ok_text "${_project_ok}")
file(GLOB_RECURSE _files "${SOURCE_DIR}/inspect/*.h" "${SOURCE_DIR}/inspect/*.hpp"
     "${SOURCE_DIR}/inspect/*.cc" "${SOURCE_DIR}/inspect/*.cpp")
set(_bad "")
foreach(f ${_files})
  file(STRINGS "${f}" _incs REGEX "^[ \t]*#[ \t]*include")
  foreach(l ${_incs})
    if(l MATCHES "#[ \t]*include[ \t]*\"([^\"]+)\"")
      set(h "${CMAKE_MATCH_1}")
      if(NOT (h MATCHES "^inspect/[A-Za-z0-9_/]+\\.h$" AND NOT h MATCHES "\\.\\.") AND NOT h IN_LIST _project_ok)
        list(APPEND _bad "${f}: ${l}  (not a robot-side header: inspect/*, or ${_project_ok_text})")
      endif()
    elseif(l MATCHES "#[ \t]*include[ \t]*<([^>]+)>")
      set(h "${CMAKE_MATCH_1}")
      if(NOT h MATCHES "${_system_ok_regex}")
        list(APPEND _bad "${f}: ${l}  (system header not on the whitelist in tests/layering.cmake)")
      endif()
    else()
      list(APPEND _bad "${f}: ${l}  (an #include that is not \"...\" or <...>)")
    endif()
  endforeach()
  file(STRINGS "${f}" _code REGEX "${_forbidden_code_regex}")
  foreach(l ${_code})
    if(NOT l MATCHES "^[ \t]*//")
      list(APPEND _bad "${f}: ${l}  (inspect/ reads no files and no environment)")
    endif()
  endforeach()
endforeach()
file(GLOB_RECURSE _cmake "${SOURCE_DIR}/inspect/CMakeLists.txt")
foreach(f ${_cmake})
  file(STRINGS "${f}" _links REGEX "preflight_(render|scenarios|cli)")
  foreach(l ${_links})
    if(NOT l MATCHES "^[ \t]*#")
      list(APPEND _bad "${f}: ${l}")
    endif()
  endforeach()
endforeach()
if(_bad)
  string(REPLACE ";" "\n  " _msg "${_bad}")
  message(FATAL_ERROR "inspect/ must see only what the robot has (SPEC invariant 1):\n  ${_msg}")
endif()
message(STATUS "layering: inspect/ includes only robot-side headers (${CMAKE_CURRENT_LIST_FILE})")

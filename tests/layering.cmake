# SPEC invariant 1: inspect/ (the system under test) never sees ground truth. It must not
# include render/ or scenarios/ headers nor link their libraries. Run as a ctest
# (`layering/inspect_isolated`) and at configure time (tests/CMakeLists.txt).
#   cmake -DSOURCE_DIR=<repo> -P tests/layering.cmake
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "layering.cmake: pass -DSOURCE_DIR=<repo root>")
endif()
file(GLOB_RECURSE _files "${SOURCE_DIR}/inspect/*.h" "${SOURCE_DIR}/inspect/*.hpp"
     "${SOURCE_DIR}/inspect/*.cc" "${SOURCE_DIR}/inspect/*.cpp" "${SOURCE_DIR}/inspect/CMakeLists.txt")
set(_bad "")
foreach(f ${_files})
  file(STRINGS "${f}" _lines REGEX "#[ \t]*include[ \t]*[<\"](\\.\\./)*(render|scenarios)/")
  foreach(l ${_lines})
    list(APPEND _bad "${f}: ${l}")
  endforeach()
  file(STRINGS "${f}" _links REGEX "preflight_(render|scenarios)")
  foreach(l ${_links})
    if(NOT l MATCHES "^[ \t]*#")
      list(APPEND _bad "${f}: ${l}")
    endif()
  endforeach()
endforeach()
if(_bad)
  string(REPLACE ";" "\n  " _msg "${_bad}")
  message(FATAL_ERROR "inspect/ must not use render/ or scenarios/ (SPEC invariant 1):\n  ${_msg}")
endif()
message(STATUS "layering: inspect/ is isolated from render/ and scenarios/ (${CMAKE_CURRENT_LIST_FILE})")

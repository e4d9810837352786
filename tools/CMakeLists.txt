# tools: the `preflight` command line. Sub-commands live in cmd_*.cc and register themselves
# (tools/command.h). preflight_cli_lib is an OBJECT library so the static registrars are kept.
file(GLOB TOOLS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM TOOLS_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(preflight_cli_lib OBJECT ${TOOLS_SOURCES})
target_include_directories(preflight_cli_lib PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
set(_cli_libs preflight_assets preflight_sim)
foreach(lib preflight_render preflight_scenarios preflight_inspect)
  if(TARGET ${lib})
    list(APPEND _cli_libs ${lib})
  endif()
endforeach()
target_link_libraries(preflight_cli_lib PUBLIC ${_cli_libs} CLI11::CLI11 nlohmann_json::nlohmann_json
                      yaml-cpp Threads::Threads PRIVATE preflight_warnings)
# OpenCV for image encoding in the report (headers stay in tools/*.cc).
target_include_directories(preflight_cli_lib SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(preflight_cli_lib PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
# The demo's hangar scenario is the shipped example, embedded so the binary runs anywhere.
set(_demo_scenario ${PROJECT_SOURCE_DIR}/scenarios/examples/hangar_skin_scan.yaml)
set(_demo_walk ${PROJECT_SOURCE_DIR}/scenarios/examples/demo_oxygen_bay.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_demo_scenario} ${_demo_walk})
file(READ ${_demo_scenario} PREFLIGHT_DEMO_HANGAR_YAML)
file(READ ${_demo_walk} PREFLIGHT_DEMO_WALK_YAML)
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/generated/preflight_demo_scenarios.h
     CONTENT "#pragma once\n// Generated from scenarios/examples/hangar_skin_scan.yaml and demo_oxygen_bay.yaml at configure time.\nnamespace preflight::cli {\ninline constexpr const char* kDemoHangarYaml = R\"PFYAML(@PREFLIGHT_DEMO_HANGAR_YAML@)PFYAML\";\ninline constexpr const char* kDemoWalkYaml = R\"PFYAML(@PREFLIGHT_DEMO_WALK_YAML@)PFYAML\";\n}\n"
     @ONLY)
add_executable(preflight main.cc)
target_link_libraries(preflight PRIVATE preflight_cli_lib preflight_warnings)

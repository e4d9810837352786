cmake_minimum_required(VERSION 3.22)
project(preflight VERSION 0.1.0 LANGUAGES C CXX)

# preflight — simulation-backed synthetic test harness for robotic aircraft inspection.
# Module layers (one way): sim -> assets -> render -> scenarios -> tools.
# inspect (the system under test) depends on sim and assets only; see tests/layering.cmake.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PREFLIGHT_BUILD_TESTS "Build GoogleTest suites" ON)
option(PREFLIGHT_BUILD_BENCH "Build Google Benchmark programs" ON)
# tools/build.sh (both README commands, hence CI) turns warnings into errors; a plain cmake does not.
option(PREFLIGHT_WERROR "Treat compiler warnings as errors" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(PreflightVersion)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(assimp REQUIRED)
find_package(Threads REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d ximgproc)
find_package(PCL 1.12 REQUIRED COMPONENTS common kdtree search features surface segmentation filters io)
find_package(PkgConfig REQUIRED)
find_package(JPEG REQUIRED)  # render/effects.cc codes JPEG with libjpeg directly
find_package(meshoptimizer REQUIRED)  # the rasterizer's levels of detail (render/raster)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
if(PREFLIGHT_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PREFLIGHT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
# Mesa's own version (OSMesa's pkg-config version is its API version, 8.0.0).
set(MESA_VERSION "osmesa ${OSMESA_VERSION}")
execute_process(COMMAND dpkg-query -W -f=\${Version} libosmesa6 OUTPUT_VARIABLE _mesa_pkg ERROR_QUIET
                OUTPUT_STRIP_TRAILING_WHITESPACE)
if(_mesa_pkg)
  set(MESA_VERSION "${_mesa_pkg} (osmesa ${OSMESA_VERSION})")
endif()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/cmake/preflight_deps.h.in
               ${PROJECT_BINARY_DIR}/generated/preflight_deps.h @ONLY)

# Warnings as an INTERFACE target (HOUSE_STYLE: Build).
add_library(preflight_warnings INTERFACE)
target_compile_options(preflight_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)
if(PREFLIGHT_WERROR)
  target_compile_options(preflight_warnings INTERFACE -Werror)
endif()

# Common settings for every preflight library: sources at the repo root are included as
# "module/file.h".
function(preflight_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                             $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated> $<INSTALL_INTERFACE:include/preflight>)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC} PRIVATE $<BUILD_INTERFACE:preflight_warnings> ${ARG_PRIVATE})
  # Installed as preflight::<module> (preflight_inspect -> preflight::inspect), see "Package" below.
  string(REPLACE "preflight_" "" _export_name ${name})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${_export_name})
  install(TARGETS ${name} EXPORT preflightTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

add_subdirectory(sim)
add_subdirectory(assets)
add_subdirectory(render)
add_subdirectory(inspect)
add_subdirectory(scenarios)
add_subdirectory(tools)

# Package: `cmake --install build --prefix P` installs the `preflight` command, the libraries
# (preflight::sim, ::assets, ::render, ::inspect, ::scenarios), their headers under
# P/include/preflight (included as "inspect/cloud/fuselage_inspector.h", as in this tree) and a
# package config, so another CMake project links the inspectors or the harness with
#   find_package(preflight REQUIRED)  target_link_libraries(app PRIVATE preflight::inspect)
# (tests/package/: ctest package/FindPackageConsumer builds and runs such a project).
install(TARGETS preflight RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(_module sim assets render inspect scenarios)
  install(DIRECTORY ${_module}/ DESTINATION include/preflight/${_module} FILES_MATCHING PATTERN "*.h"
          PATTERN "examples" EXCLUDE)
endforeach()
install(FILES ${PROJECT_BINARY_DIR}/generated/preflight_version.h ${PROJECT_BINARY_DIR}/generated/preflight_deps.h
        DESTINATION include/preflight)
set(_pkg_dir ${CMAKE_INSTALL_LIBDIR}/cmake/preflight)
install(EXPORT preflightTargets NAMESPACE preflight:: DESTINATION ${_pkg_dir})
configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/cmake/preflightConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/preflightConfig.cmake INSTALL_DESTINATION ${_pkg_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/preflightConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/preflightConfig.cmake ${PROJECT_BINARY_DIR}/preflightConfigVersion.cmake
        DESTINATION ${_pkg_dir})

if(PREFLIGHT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PREFLIGHT_BUILD_BENCH)
  add_subdirectory(bench)
endif()

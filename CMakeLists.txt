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
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC} PRIVATE preflight_warnings ${ARG_PRIVATE})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

add_subdirectory(sim)
add_subdirectory(assets)
add_subdirectory(render)
add_subdirectory(inspect)
add_subdirectory(scenarios)
add_subdirectory(tools)

if(PREFLIGHT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PREFLIGHT_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# A project outside preflight that uses its installed package (tests/package/find_package_test.sh):
# the inspector library alone (what a robot would link) and the harness (scenarios).
cmake_minimum_required(VERSION 3.22)
project(preflight_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(preflight 0.1 REQUIRED)
add_executable(robot_side robot_side.cc)
target_link_libraries(robot_side PRIVATE preflight::inspect)
add_executable(harness_side harness_side.cc)
target_link_libraries(harness_side PRIVATE preflight::scenarios)

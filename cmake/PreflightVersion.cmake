# Version string: `git describe` of the source tree when available, else the project version.
# Written to generated/preflight_version.h, refreshed at configure time.
find_package(Git QUIET)
set(PREFLIGHT_GIT_DESCRIBE "")
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE PREFLIGHT_GIT_DESCRIBE
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
if(PREFLIGHT_GIT_DESCRIBE STREQUAL "")
  set(PREFLIGHT_GIT_DESCRIBE "unknown")
endif()
set(PREFLIGHT_VERSION_STRING "${PROJECT_VERSION}+${PREFLIGHT_GIT_DESCRIBE}")
configure_file(${CMAKE_CURRENT_LIST_DIR}/preflight_version.h.in
               ${PROJECT_BINARY_DIR}/generated/preflight_version.h @ONLY)

# Tests: tests/<module>/<name>_test.cc, one executable per file, ctest names "module/Suite.Test".
include(GoogleTest)

# Layering check at configure time (link closures of every library).
function(_preflight_link_closure target out)
  set(_seen "")
  set(_todo ${target})
  while(_todo)
    list(POP_FRONT _todo t)
    if(NOT TARGET ${t} OR t IN_LIST _seen)
      continue()
    endif()
    list(APPEND _seen ${t})
    get_target_property(_libs ${t} LINK_LIBRARIES)
    get_target_property(_ilibs ${t} INTERFACE_LINK_LIBRARIES)
    foreach(l ${_libs} ${_ilibs})
      if(l AND NOT l MATCHES "NOTFOUND$")
        string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" l "${l}")
        list(APPEND _todo ${l})
      endif()
    endforeach()
  endwhile()
  set(${out} ${_seen} PARENT_SCOPE)
endfunction()
# The whole layer table (README "Layers"): each library's link closure holds only the layers below it.
set(_layer_forbidden_preflight_sim preflight_assets preflight_render preflight_inspect preflight_scenarios preflight_cli_lib)
set(_layer_forbidden_preflight_assets preflight_render preflight_inspect preflight_scenarios preflight_cli_lib)
set(_layer_forbidden_preflight_render preflight_inspect preflight_scenarios preflight_cli_lib)
set(_layer_forbidden_preflight_inspect preflight_render preflight_scenarios preflight_cli_lib)
set(_layer_forbidden_preflight_scenarios preflight_cli_lib)
foreach(lib preflight_sim preflight_assets preflight_render preflight_inspect preflight_scenarios)
  if(TARGET ${lib})
    _preflight_link_closure(${lib} _closure)
    foreach(forbidden ${_layer_forbidden_${lib}})
      if(forbidden IN_LIST _closure)
        message(FATAL_ERROR "${lib} links ${forbidden}: the layers are sim -> assets -> render -> scenarios -> tools, "
                            "and inspect (sim, assets only) must never see ground truth (SPEC invariant 1)")
      endif()
    endforeach()
  endif()
endforeach()
add_test(NAME layering/inspect_isolated
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering.cmake)
if(TARGET preflight_inspect)
  add_test(NAME layering/inspect_symbols
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DINSPECT=$<TARGET_FILE:preflight_inspect>
                   "-DALLOWED=$<TARGET_FILE:preflight_sim>$<SEMICOLON>$<TARGET_FILE:preflight_assets>"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/layering_symbols.cmake)
endif()

set(_module_libs_sim preflight_sim)
set(_module_libs_assets preflight_assets)
set(_module_libs_render preflight_render)
set(_module_libs_scenarios preflight_scenarios)
set(_module_libs_inspect preflight_inspect)
set(_module_libs_tools preflight_cli_lib)

file(GLOB _test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${_test_dirs})
  if(NOT IS_DIRECTORY ${dir})
    continue()
  endif()
  get_filename_component(module ${dir} NAME)
  # Recursive: tests/inspect/image/x_test.cc builds as inspect_image_x_test, ctest "inspect/...".
  file(GLOB_RECURSE _tests CONFIGURE_DEPENDS ${dir}/*_test.cc)
  foreach(src ${_tests})
    get_filename_component(name ${src} NAME_WE)
    file(RELATIVE_PATH _rel ${dir} ${src})
    get_filename_component(_sub ${_rel} DIRECTORY)
    string(REPLACE "/" "_" _sub "${_sub}")
    if(_sub)
      set(exe ${module}_${_sub}_${name})
    else()
      set(exe ${module}_${name})
    endif()
    add_executable(${exe} ${src})
    set(_libs "")
    foreach(lib ${_module_libs_${module}})
      if(TARGET ${lib})
        list(APPEND _libs ${lib})
      endif()
    endforeach()
    target_link_libraries(${exe} PRIVATE ${_libs} GTest::gtest GTest::gtest_main preflight_warnings
                          nlohmann_json::nlohmann_json yaml-cpp)
    target_compile_definitions(${exe} PRIVATE PREFLIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                               PREFLIGHT_BINARY_DIR="${PROJECT_BINARY_DIR}")
    if(module STREQUAL "scenarios")
      # Decodes the cloud pictures' PNGs (scenarios/cloud_picture.h) to compare pixels.
      target_include_directories(${exe} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
      target_link_libraries(${exe} PRIVATE opencv_core opencv_imgcodecs)
    endif()
    if(module STREQUAL "tools")
      add_dependencies(${exe} preflight)  # the CLI tests run the built binary
    endif()
    gtest_discover_tests(${exe} TEST_PREFIX "${module}/" DISCOVERY_TIMEOUT 60
                         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endforeach()
endforeach()

# Issue 24 acceptance: a sweep killed 20 times resumes to the bytes of an uninterrupted run.
if(TARGET preflight)
  add_test(NAME tools/SweepResume.KilledTwentyTimesEndsByteIdentical
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/resume_kill_test.sh $<TARGET_FILE:preflight>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/resume_kill)
endif()

# Issue 20 acceptance: a sweep as a Slurm job array + merge on a single-node Slurm this test starts
# (tests/slurm/cluster.sh, as root), equal to the one-process sweep; a cancelled task resumed.
if(TARGET preflight)
  add_test(NAME slurm/SlurmCluster.ArrayMergeEqualsOneProcessAndResumesACancelledTask
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_test.sh $<TARGET_FILE:preflight>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/slurm_cluster)
  set_tests_properties(slurm/SlurmCluster.ArrayMergeEqualsOneProcessAndResumesACancelledTask PROPERTIES
                       TIMEOUT 1200 RUN_SERIAL TRUE)
endif()

# Issue 19: the dataset read by an independent reader (Python json + a pycocotools-style RLE
# decoder + OpenCV's Python imread + hashlib), shard + merge byte-identical, resume after kills.
find_program(PREFLIGHT_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(TARGET preflight AND PREFLIGHT_PYTHON3)
  add_test(NAME tools/DatasetReader.CocoMasksMatchInstanceAndShardsMergeByteIdentical
           COMMAND ${PREFLIGHT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tools/dataset_reader_test.py
                   $<TARGET_FILE:preflight> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dataset_reader)
  set_tests_properties(tools/DatasetReader.CocoMasksMatchInstanceAndShardsMergeByteIdentical PROPERTIES SKIP_RETURN_CODE 77)
  add_test(NAME tools/DatasetReader.Open3dReadsThePlyCloudsWithTheirLabels
           COMMAND ${PREFLIGHT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tools/dataset_cloud_reader.py
                   $<TARGET_FILE:preflight> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dataset_cloud_reader)
  set_tests_properties(tools/DatasetReader.Open3dReadsThePlyCloudsWithTheirLabels PROPERTIES SKIP_RETURN_CODE 77)
endif()
if(TARGET preflight)
  add_test(NAME tools/DatasetResume.KilledMidSampleEndsByteIdentical
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/dataset_resume_kill_test.sh $<TARGET_FILE:preflight>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dataset_resume_kill)
endif()
# The install tree is a package another CMake project can use (find_package(preflight)).
if(TARGET preflight AND TARGET preflight_scenarios)
  add_test(NAME package/FindPackageConsumer
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/find_package_test.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/package_consumer)
  set_tests_properties(package/FindPackageConsumer PROPERTIES TIMEOUT 600)
endif()
# The --clouds test reads the PCD files with PCL's own reader.
if(TARGET tools_dataset_cloud_test)
  target_include_directories(tools_dataset_cloud_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(tools_dataset_cloud_test PRIVATE ${PCL_LIBRARIES})
endif()

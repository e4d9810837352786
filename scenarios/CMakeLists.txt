# scenarios: scenario and sweep files, seeded sampling, case records, the closed-loop runner,
# metrics and reports.
file(GLOB_RECURSE SCENARIOS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(SCENARIOS_SOURCES)
  set(_scen_public preflight_assets preflight_sim)
  # The closed-loop runner drives the systems under test (inspect/) with the harness's data;
  # inspect/ itself never links scenarios/ (tests/layering.cmake).
  foreach(lib preflight_render preflight_inspect)
    if(TARGET ${lib})
      list(APPEND _scen_public ${lib})
    endif()
  endforeach()
  # SHA-256 of the dataset manifest (scenarios/dataset.cc).
  find_package(OpenSSL REQUIRED COMPONENTS Crypto)
  preflight_library(preflight_scenarios SOURCES ${SCENARIOS_SOURCES}
    PUBLIC ${_scen_public}
    PRIVATE yaml-cpp nlohmann_json::nlohmann_json Threads::Threads opencv_core opencv_imgproc opencv_imgcodecs
            OpenSSL::Crypto)
  # OpenCV (cloud pictures in reports) stays in .cc files.
  target_include_directories(preflight_scenarios SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()

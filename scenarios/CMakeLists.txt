# scenarios: scenario and sweep files, seeded sampling, case records, the closed-loop runner,
# metrics and reports.
file(GLOB SCENARIOS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(SCENARIOS_SOURCES)
  set(_scen_public preflight_assets preflight_sim)
  if(TARGET preflight_render)
    list(APPEND _scen_public preflight_render)
  endif()
  preflight_library(preflight_scenarios SOURCES ${SCENARIOS_SOURCES}
    PUBLIC ${_scen_public}
    PRIVATE yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)
endif()

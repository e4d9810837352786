# sim: the lowest layer. Common utilities (errors, deterministic RNG, atomic files, versions),
# frames, the PTZ camera and its calibration, blind pointing, localization error, scanner rig.
file(GLOB_RECURSE SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
preflight_library(preflight_sim SOURCES ${SIM_SOURCES}
  PUBLIC Eigen3::Eigen
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json)

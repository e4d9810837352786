# assets: meshes, the built-in parametric A320, the item catalog and checkpoints, mesh I/O.
file(GLOB_RECURSE ASSETS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
preflight_library(preflight_assets SOURCES ${ASSETS_SOURCES}
  PUBLIC preflight_sim
  PRIVATE assimp::assimp nlohmann_json::nlohmann_json)

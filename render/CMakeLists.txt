# render: raster/ (OSMesa) and ray/ (Embree) backends behind small interfaces, camera effects.
# Backends' headers stay in .cc files (pImpl).
file(GLOB_RECURSE RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(RENDER_SOURCES)
  preflight_library(preflight_render SOURCES ${RENDER_SOURCES}
    PUBLIC preflight_assets preflight_sim
    PRIVATE embree PkgConfig::OSMESA meshoptimizer::meshoptimizer JPEG::JPEG ${OpenCV_LIBS} nlohmann_json::nlohmann_json Threads::Threads)
  target_include_directories(preflight_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()

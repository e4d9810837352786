# inspect: THE SYSTEM UNDER TEST. It sees only what the robot has (image or cloud, PTZ state and
# calibrated intrinsics, the believed pose, the item catalog and CAD meshes). It must never link
# or include render/ or scenarios/ (SPEC invariant 1); tests/layering.cmake enforces it.
file(GLOB_RECURSE INSPECT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(INSPECT_SOURCES)
  preflight_library(preflight_inspect SOURCES ${INSPECT_SOURCES}
    PUBLIC preflight_assets preflight_sim
    PRIVATE ${OpenCV_LIBS} ${PCL_LIBRARIES})
  target_include_directories(preflight_inspect SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  # OpenCV's headers are visible to the targets that link inspect (its tests include the
  # internal inspect/image/image_internal.h). No public header of inspect/ includes OpenCV.
  target_include_directories(preflight_inspect SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
endif()

# dualarm::vision — the AprilTag pipeline: detection (libapriltag), per-tag planar poses with both
# solutions (OpenCV IPPE_SQUARE), the plane vote and refinement, calibration files, the per-camera
# pipeline thread and its lock-free queue to the cycle. Depends on dualarm::control (the camera
# seam and the tag layout), OpenCV and libapriltag. Not real-time itself except where marked; the
# cycle only touches the queue's consumer side and the pose composition.
file(GLOB DUALARM_VISION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(dualarm_vision ${DUALARM_VISION_SOURCES})
add_library(dualarm::vision ALIAS dualarm_vision)
target_include_directories(dualarm_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dualarm_vision
  PUBLIC dualarm::control Threads::Threads
  PRIVATE PkgConfig::APRILTAG opencv_core opencv_imgproc opencv_calib3d opencv_imgcodecs opencv_videoio yaml-cpp
          dualarm_warnings)
target_compile_features(dualarm_vision PUBLIC cxx_std_20)

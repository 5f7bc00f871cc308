# The vision module: the camera model, the renderer of runs (`softshape render`), the tip tracker,
# its calibration and the comparison with a log (`softshape track`; docs/tracking.md). Built only
# when OpenCV is found (cmake/SoftshapeOpenCV.cmake).
include(SoftshapeOpenCV)
if(NOT SOFTSHAPE_HAVE_OPENCV)
  return()
endif()
softshape_add_module(vision
  SOURCES camera.cpp calibration.cpp render.cpp video_io.cpp tracker.cpp compare.cpp
  DEPS softshape::kinematics softshape::model softshape::runlog softshape::core ${OpenCV_LIBS}
  PRIVATE_DEPS yaml-cpp fmt::fmt)
target_include_directories(softshape_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(softshape_vision PUBLIC SOFTSHAPE_HAVE_VISION=1)

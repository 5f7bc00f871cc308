if(NOT TARGET softshape_vision)
  return()
endif()
softshape_add_test(vision_test
  SOURCES camera_test.cpp render_test.cpp calibration_test.cpp tracker_test.cpp
  LIBS softshape::vision softshape::experiment
  LABELS unit)

if(NOT TARGET softshape_vision)
  return()
endif()
softshape_add_test(vision_test
  SOURCES camera_test.cpp render_test.cpp calibration_test.cpp tracker_test.cpp
  LIBS softshape::vision softshape::experiment
  LABELS unit)

# The commands end to end: `softshape render` outputs read back with OpenCV, `softshape track` on
# a rendered video, and bad input (exit status 2 with the file, field and value named).
if(TARGET softshape)
  softshape_add_test(vision_cli_test
    SOURCES cli_test.cpp
    LIBS softshape::vision softshape::experiment
    LABELS integration)
  target_compile_definitions(vision_cli_test PRIVATE SOFTSHAPE_CLI_PATH="$<TARGET_FILE:softshape>")
  add_dependencies(vision_cli_test softshape)
endif()

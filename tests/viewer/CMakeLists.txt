softshape_add_test(viewer_test SOURCES viewer_test.cpp
  LIBS softshape::viewer softshape::kinematics softshape::runlog LABELS unit)

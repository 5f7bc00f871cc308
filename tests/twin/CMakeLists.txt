softshape_add_test(twin_test SOURCES twin_test.cpp device_faults_test.cpp realtime_robot_test.cpp
  LIBS softshape::twin softshape::model LABELS integration)

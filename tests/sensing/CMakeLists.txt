softshape_add_test(sensing_test SOURCES imu_test.cpp encoder_velocity_test.cpp shape_estimator_test.cpp
  LIBS softshape::sensing)

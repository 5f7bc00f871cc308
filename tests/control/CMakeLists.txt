softshape_add_test(control_test SOURCES saturation_test.cpp controller_test.cpp
  LIBS softshape::control LABELS unit)
softshape_add_test(control_reference_test SOURCES reference_test.cpp
  LIBS softshape::control LABELS unit)
softshape_add_test(control_closed_loop_test SOURCES closed_loop_test.cpp
  LIBS softshape::control LABELS unit)
softshape_add_test(control_stack_test SOURCES control_stack_test.cpp
  LIBS softshape::control softshape::kinematics LABELS unit)
softshape_add_test(control_sampled_stability_test SOURCES sampled_stability_test.cpp
  LIBS softshape::control softshape::model LABELS unit)

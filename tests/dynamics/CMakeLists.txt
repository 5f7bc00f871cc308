softshape_add_test(dynamics_test SOURCES dynamics_test.cpp equilibrium_test.cpp derivatives_test.cpp LIBS softshape::dynamics LABELS "unit;property")

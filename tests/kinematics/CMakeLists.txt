softshape_add_test(kinematics_test SOURCES kinematics_test.cpp LIBS softshape::kinematics)

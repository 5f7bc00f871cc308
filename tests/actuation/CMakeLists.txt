softshape_add_test(actuation_test SOURCES actuator_limits_test.cpp allocation_test.cpp current_test.cpp LIBS
                   softshape::actuation)

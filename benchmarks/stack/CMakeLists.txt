if(TARGET softshape_control)
  softshape_add_benchmark(control_stack_benchmark SOURCES control_stack_benchmark.cpp
                          LIBS softshape::control softshape::kinematics)
endif()

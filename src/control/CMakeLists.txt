softshape_add_module(control
  SOURCES saturation.cpp controller.cpp gains.cpp reference.cpp control_stack.cpp
    sampled_stability.cpp
  DEPS softshape::dynamics softshape::actuation softshape::sensing)

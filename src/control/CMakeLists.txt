softshape_add_module(control
  SOURCES saturation.cpp controller.cpp gains.cpp reference.cpp
  DEPS softshape::dynamics)

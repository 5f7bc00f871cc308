softshape_add_module(twin
  SOURCES simulated_robot.cpp digital_twin_devices.cpp
  DEPS softshape::sim softshape::hw softshape::sensing)

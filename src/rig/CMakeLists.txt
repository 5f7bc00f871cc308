softshape_add_module(rig
  SOURCES rig_config.cpp rig_runner.cpp rig_start.cpp
  DEPS softshape::control softshape::hw softshape::rt softshape::runlog softshape::loop
  PRIVATE_DEPS yaml-cpp fmt::fmt)

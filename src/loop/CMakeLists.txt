# The loop module: the one closed loop (read → update → write → log) and its backend interface,
# with the in-process simulated robot as a backend (docs/architecture.md).
softshape_add_module(loop
  SOURCES closed_loop.cpp sim_backend.cpp
  DEPS softshape::control softshape::sim softshape::runlog softshape::sensing softshape::kinematics
  PRIVATE_DEPS fmt::fmt)

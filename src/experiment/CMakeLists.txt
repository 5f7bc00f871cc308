# The experiment module: metrics and report tables; runner, specs and tuner files join via the glob.
file(GLOB experiment_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
softshape_add_module(experiment SOURCES ${experiment_sources} DEPS softshape::core PRIVATE_DEPS fmt::fmt)

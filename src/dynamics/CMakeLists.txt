file(GLOB dynamics_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
softshape_add_module(dynamics SOURCES ${dynamics_sources} DEPS softshape::kinematics)

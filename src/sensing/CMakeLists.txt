file(GLOB sensing_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
softshape_add_module(sensing SOURCES ${sensing_sources} DEPS softshape::kinematics)

file(GLOB actuation_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
softshape_add_module(actuation SOURCES ${actuation_sources} DEPS softshape::model)

# Sources are globbed so several people can add files to this module without editing this list.
file(GLOB model_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
softshape_add_module(model SOURCES ${model_sources} DEPS softshape::math softshape::core PRIVATE_DEPS yaml-cpp::yaml-cpp fmt::fmt)
target_compile_definitions(softshape_model PRIVATE SOFTSHAPE_DATA_DIR_DEFAULT="${SOFTSHAPE_DATA_DIR}")

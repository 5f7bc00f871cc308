file(GLOB loop_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
softshape_add_test(loop_test SOURCES ${loop_tests} LIBS softshape::loop LABELS unit)

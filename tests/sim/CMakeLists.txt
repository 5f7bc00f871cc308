file(GLOB sim_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
softshape_add_test(sim_test SOURCES ${sim_tests} LIBS softshape::sim)

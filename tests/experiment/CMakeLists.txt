file(GLOB experiment_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
softshape_add_test(experiment_test SOURCES ${experiment_test_sources} LIBS softshape::experiment LABELS unit)

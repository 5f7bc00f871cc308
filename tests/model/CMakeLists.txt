file(GLOB model_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
softshape_add_test(model_test SOURCES ${model_tests} LIBS softshape::model)

# One test executable for the whole hw module, from every *_test.cpp in this folder.
file(GLOB hw_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
softshape_add_test(hw_test SOURCES ${hw_test_sources} LIBS softshape::hw Threads::Threads LABELS unit)

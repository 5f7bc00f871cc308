softshape_add_benchmark(actsense_benchmark SOURCES actsense_benchmark.cpp
  LIBS softshape::actuation softshape::sensing)
# The SV2 test robot (tests/testing/sample_robots.hpp) is shared with the tests.
target_include_directories(actsense_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests/testing
  ${PROJECT_SOURCE_DIR}/tests/actuation)

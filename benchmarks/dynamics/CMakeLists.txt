softshape_add_benchmark(dynamics_benchmark SOURCES dynamics_benchmark.cpp LIBS softshape::dynamics)
target_include_directories(dynamics_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests/testing)

softshape_add_benchmark(control_bench SOURCES control_bench.cpp LIBS softshape::control)
target_include_directories(control_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/testing)

softshape_add_benchmark(sim_benchmark SOURCES sim_benchmark.cpp LIBS softshape::sim softshape::loop softshape::control softshape::runlog)
# sample_robots.hpp (robots built in code) is header-only.
target_include_directories(sim_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests/testing)

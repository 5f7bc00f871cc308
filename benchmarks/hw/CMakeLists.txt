softshape_add_benchmark(hw_bus_benchmark SOURCES dynamixel_bus_benchmark.cpp LIBS softshape::hw)

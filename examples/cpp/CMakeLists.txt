# A program built against an installed softshape (docs/install.md):
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-example
cmake_minimum_required(VERSION 3.25)
project(softshape_example LANGUAGES CXX)
find_package(softshape 0.1 REQUIRED)
add_executable(softshape_example main.cpp)
target_link_libraries(softshape_example PRIVATE softshape::softshape)

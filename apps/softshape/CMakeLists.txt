find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(softshape ${app_sources})
target_link_libraries(softshape PRIVATE softshape::dynamics softshape::model softshape::control softshape::sim
                      softshape::experiment CLI11::CLI11
                      nlohmann_json::nlohmann_json fmt::fmt)
softshape_target_warnings(softshape)
# CLI11 2.1 templates trip GCC 12 -Wnull-dereference false positives inside std::string.
target_compile_options(softshape PRIVATE -Wno-null-dereference)
install(TARGETS softshape RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

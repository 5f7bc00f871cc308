# The installed package (docs/install.md): install into a temporary prefix, relocate it, build and
# run examples/cpp against it with find_package and with pkg-config (package_test.sh). The
# consumer gets this build's compiler and linker flags (the sanitizer builds need them).
if(NOT SOFTSHAPE_BUILD_APPS OR NOT TARGET softshape_experiment)
  return()
endif()
add_test(NAME packaging.install_and_consume
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/work "${CMAKE_CXX_FLAGS}" "${CMAKE_EXE_LINKER_FLAGS}")
set_tests_properties(packaging.install_and_consume PROPERTIES LABELS integration TIMEOUT 900)

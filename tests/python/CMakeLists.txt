# pytest over the Python module (docs/python.md), from CTest; only when the module is built.
if(NOT TARGET softshape_python)
  return()
endif()
add_test(NAME python.pytest
  COMMAND ${SOFTSHAPE_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.pytest PROPERTIES LABELS integration
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SOFTSHAPE_CLI=$<TARGET_FILE:softshape>;SOFTSHAPE_TEST_DIR=${CMAKE_CURRENT_BINARY_DIR}")

# pytest over the Python module (docs/python.md), from CTest; only when the module is built.
if(NOT TARGET softshape_python)
  return()
endif()
set(python_test_env
  "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SOFTSHAPE_CLI=$<TARGET_FILE:softshape>;SOFTSHAPE_TEST_DIR=${CMAKE_CURRENT_BINARY_DIR}")
add_test(NAME python.pytest
  COMMAND ${SOFTSHAPE_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
          --ignore=${CMAKE_CURRENT_SOURCE_DIR}/test_viewer.py ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.pytest PROPERTIES LABELS integration ENVIRONMENT "${python_test_env}")
# The viewer page in headless Chromium (docs/visualisation.md); skipped, saying why, without
# chromium, chromium-driver or python3-selenium.
add_test(NAME python.viewer
  COMMAND ${SOFTSHAPE_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider -rs
          ${CMAKE_CURRENT_SOURCE_DIR}/test_viewer.py)
set_tests_properties(python.viewer PROPERTIES LABELS integration ENVIRONMENT "${python_test_env}"
  TIMEOUT 300)

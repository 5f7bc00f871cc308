softshape_add_test(runlog_test SOURCES runlog_test.cpp LIBS softshape::runlog LABELS unit)

# A log written by the library, read by pandas and numpy (tests/runlog/test_log_python.py).
add_executable(runlog_write_sample write_sample.cpp)
target_link_libraries(runlog_write_sample PRIVATE softshape::runlog)
softshape_target_warnings(runlog_write_sample)
set(runlog_sample "${CMAKE_CURRENT_BINARY_DIR}/python_sample.csv")
add_test(NAME runlog_python_write_sample COMMAND runlog_write_sample "${runlog_sample}")
set_tests_properties(runlog_python_write_sample PROPERTIES
  FIXTURES_SETUP runlog_python_sample LABELS unit)
add_test(NAME runlog_python
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_log_python.py
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(runlog_python PROPERTIES
  FIXTURES_REQUIRED runlog_python_sample LABELS unit
  ENVIRONMENT "SOFTSHAPE_TEST_LOG=${runlog_sample}")

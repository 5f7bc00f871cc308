softshape_add_test(core_test SOURCES expected_test.cpp clock_test.cpp suggest_test.cpp LIBS softshape::core)

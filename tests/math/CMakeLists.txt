softshape_add_test(math_test SOURCES pcc_functions_test.cpp so3_test.cpp quadrature_test.cpp small_dense_test.cpp
                   LIBS softshape::math)

softshape_add_module(math SOURCES pcc_functions.cpp so3.cpp quadrature.cpp DEPS softshape::core)

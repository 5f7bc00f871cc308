softshape_add_module(core SOURCES core.cpp suggest.cpp DEPS Eigen3::Eigen Threads::Threads)

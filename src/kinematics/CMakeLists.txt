softshape_add_module(kinematics SOURCES kinematics.cpp DEPS softshape::model)

find_package(SUNDIALS REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
softshape_add_module(sim
  SOURCES plant.cpp integrators.cpp rosenbrock_integrator.cpp cvode_integrator.cpp sensors.cpp
  DEPS softshape::dynamics softshape::actuation
  PRIVATE_DEPS SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)

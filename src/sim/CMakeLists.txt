find_package(SUNDIALS REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
find_package(nlohmann_json REQUIRED)
softshape_add_module(sim
  SOURCES plant.cpp integrators.cpp rosenbrock_integrator.cpp cvode_integrator.cpp sensors.cpp zoh_loop.cpp
  DEPS softshape::dynamics softshape::actuation softshape::runlog
  PRIVATE_DEPS SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense
               nlohmann_json::nlohmann_json)

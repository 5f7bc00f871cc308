# The ident module: controller tuning on the simulator (Algorithm 1, NLopt) and stiffness/damping
# identification from logs (least squares, Ceres).
find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED)
if(TARGET NLopt::nlopt)
  set(softshape_nlopt_target NLopt::nlopt)
else()
  set(softshape_nlopt_target NLopt::nlopt_cxx)
endif()
softshape_add_module(ident
  SOURCES tuning.cpp identification.cpp
  DEPS softshape::control softshape::loop softshape::sim softshape::experiment softshape::runlog
  PRIVATE_DEPS Ceres::ceres ${softshape_nlopt_target} fmt::fmt)

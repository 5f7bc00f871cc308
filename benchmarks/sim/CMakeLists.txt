softshape_add_benchmark(sim_benchmark SOURCES sim_benchmark.cpp LIBS softshape::sim softshape::loop softshape::control softshape::runlog)
# sample_robots.hpp (robots built in code) is header-only.
target_include_directories(sim_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests/testing)
# MuJoCo (Debian libmujoco-dev) for the side-by-side figures, when found. By header and library:
# Debian's mujocoConfig.cmake names qhull's include folder, absent without libqhull-dev.
find_path(SOFTSHAPE_MUJOCO_INCLUDE mujoco/mujoco.h)
find_library(SOFTSHAPE_MUJOCO_LIBRARY mujoco)
if(SOFTSHAPE_MUJOCO_INCLUDE AND SOFTSHAPE_MUJOCO_LIBRARY)
  target_include_directories(sim_benchmark SYSTEM PRIVATE ${SOFTSHAPE_MUJOCO_INCLUDE})
  target_link_libraries(sim_benchmark PRIVATE ${SOFTSHAPE_MUJOCO_LIBRARY})
  target_compile_definitions(sim_benchmark PRIVATE SOFTSHAPE_HAVE_MUJOCO=1)
  message(STATUS "softshape: MuJoCo found (${SOFTSHAPE_MUJOCO_LIBRARY}); sim_benchmark runs the Peer benchmarks against it")
else()
  message(STATUS "softshape: MuJoCo not found; sim_benchmark runs softshape's side of the Peer benchmarks only")
endif()

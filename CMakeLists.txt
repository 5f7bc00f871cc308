cmake_minimum_required(VERSION 3.25)
project(softshape VERSION 0.1.0 DESCRIPTION "Model-based shape regulation of soft robots" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(SoftshapeOptions)
include(SoftshapeWarnings)
include(GNUInstallDirs)
include(SoftshapeTargets)

find_program(SOFTSHAPE_CCACHE ccache)
if(SOFTSHAPE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${SOFTSHAPE_CCACHE})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)

# Where the built-in robot and experiment files live (used when the source tree is not installed).
set(SOFTSHAPE_DATA_DIR "${PROJECT_SOURCE_DIR}" CACHE PATH "Folder holding robots/ and experiments/")

# Modules, in dependency order (docs/architecture.md). A module exists once its folder has a
# CMakeLists.txt.
set(SOFTSHAPE_MODULES core math model runlog kinematics dynamics actuation sensing control sim loop hw rt twin rig experiment viewer ident vision)
# Developers can leave out modules under construction: -DSOFTSHAPE_SKIP_MODULES="hw;rt".
set(SOFTSHAPE_SKIP_MODULES "" CACHE STRING "Modules to leave out of this build tree")
list(REMOVE_ITEM SOFTSHAPE_MODULES ${SOFTSHAPE_SKIP_MODULES})
foreach(module IN LISTS SOFTSHAPE_MODULES)
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
  endif()
endforeach()

include(SoftshapePackage)  # the installed CMake package, pkg-config file and data (docs/install.md)
if(EXISTS ${PROJECT_SOURCE_DIR}/src/python/CMakeLists.txt AND TARGET softshape_experiment)
  add_subdirectory(src/python)  # the Python module (docs/python.md), when pybind11 is found
endif()

if(SOFTSHAPE_BUILD_APPS AND EXISTS ${PROJECT_SOURCE_DIR}/apps/softshape/CMakeLists.txt)
  add_subdirectory(apps/softshape)
endif()

if(SOFTSHAPE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests/testing)
  foreach(module IN LISTS SOFTSHAPE_MODULES ITEMS apps fuzz packaging python)
    if(EXISTS ${PROJECT_SOURCE_DIR}/tests/${module}/CMakeLists.txt)
      add_subdirectory(tests/${module})
    endif()
  endforeach()
endif()

if(SOFTSHAPE_BUILD_BENCHMARKS AND EXISTS ${PROJECT_SOURCE_DIR}/benchmarks/CMakeLists.txt)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

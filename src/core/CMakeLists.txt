softshape_add_module(core SOURCES core.cpp read_file.cpp suggest.cpp text.cpp version.cpp DEPS Eigen3::Eigen Threads::Threads)
if(SOFTSHAPE_NATIVE)
  set(softshape_native_kernels 1)
else()
  set(softshape_native_kernels 0)
endif()
set_source_files_properties(version.cpp PROPERTIES
  COMPILE_DEFINITIONS "SOFTSHAPE_PROJECT_VERSION=\"${PROJECT_VERSION}\";SOFTSHAPE_NATIVE_KERNELS=${softshape_native_kernels}")

# softshape::buildinfo: gitHash() from a source generated on every build; the script rewrites it only
# when the hash changed, so a new commit recompiles one file and relinks only what links buildinfo.
set(git_hash_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/git_hash.cpp)
find_package(Git QUIET)
add_custom_target(softshape_git_hash
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${git_hash_cpp}
          -DGIT_EXECUTABLE=${GIT_EXECUTABLE} -P ${PROJECT_SOURCE_DIR}/cmake/SoftshapeGitHash.cmake
  BYPRODUCTS ${git_hash_cpp}
  VERBATIM)
add_library(softshape_buildinfo STATIC ${git_hash_cpp})
add_dependencies(softshape_buildinfo softshape_git_hash)
target_link_libraries(softshape_buildinfo PUBLIC softshape::core)
softshape_target_warnings(softshape_buildinfo)
add_library(softshape::buildinfo ALIAS softshape_buildinfo)
softshape_install_library(softshape_buildinfo buildinfo)
# Instruction-set flags across the package boundary (docs/install.md): a native build exports
# -march=native to its consumers, so that inline code (Eigen, the standard library) is compiled
# for one instruction set on both sides.
if(SOFTSHAPE_NATIVE)
  target_compile_options(softshape_core INTERFACE $<INSTALL_INTERFACE:-march=native>)
endif()

# The installed package (docs/install.md): libraries and headers, an umbrella target, a CMake
# package (softshapeConfig.cmake, softshapeConfigVersion.cmake, exported softshape::<module> and
# softshape::softshape), a pkg-config file, and the data the library and the CLI read.
include(CMakePackageConfigHelpers)

get_property(softshape_package_libraries GLOBAL PROPERTY SOFTSHAPE_PACKAGE_LIBRARIES)

# softshape::softshape: every module of this build.
add_library(softshape_softshape INTERFACE)
foreach(module IN LISTS SOFTSHAPE_MODULES)
  if(TARGET softshape_${module})
    target_link_libraries(softshape_softshape INTERFACE softshape::${module})
  endif()
endforeach()
target_link_libraries(softshape_softshape INTERFACE softshape::buildinfo)
add_library(softshape::softshape ALIAS softshape_softshape)
softshape_install_library(softshape_softshape softshape)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/softshape DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# softshape/core/version_config.hpp: the version as macros (generated, build tree and install).
set(softshape_configured_git_hash "unknown")
find_package(Git QUIET)
if(GIT_EXECUTABLE AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE out RESULT_VARIABLE rc
                  ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(rc EQUAL 0)
    set(softshape_configured_git_hash ${out})
  endif()
endif()
if(SOFTSHAPE_NATIVE)
  set(softshape_native_build 1)
else()
  set(softshape_native_build 0)
endif()
set(softshape_generated_include ${PROJECT_BINARY_DIR}/generated/include)
configure_file(${PROJECT_SOURCE_DIR}/cmake/version_config.hpp.in
               ${softshape_generated_include}/softshape/core/version_config.hpp @ONLY)
target_include_directories(softshape_core PUBLIC $<BUILD_INTERFACE:${softshape_generated_include}>)
install(FILES ${softshape_generated_include}/softshape/core/version_config.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/softshape/core)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/robots ${PROJECT_SOURCE_DIR}/experiments
        DESTINATION ${CMAKE_INSTALL_DATADIR}/softshape)
install(FILES ${PROJECT_SOURCE_DIR}/python/plot_experiment.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/softshape/python)
# The viewer's page template (web/viewer.html, .js, .css), found by the installed library and CLI.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web DESTINATION ${CMAKE_INSTALL_DATADIR}/softshape)

# The third-party packages the exported targets name (private dependencies of static libraries
# included: the consumer links them).
set(softshape_package_dependencies "find_dependency(Eigen3 3.4 NO_MODULE)\nfind_dependency(Threads)\nfind_dependency(fmt)\nfind_dependency(yaml-cpp)\n")
if(TARGET softshape_runlog OR TARGET softshape_experiment)
  string(APPEND softshape_package_dependencies "find_dependency(nlohmann_json)\n")
endif()
if(SOFTSHAPE_HAVE_MATIO)
  string(APPEND softshape_package_dependencies
         "find_dependency(PkgConfig)\npkg_check_modules(MATIO REQUIRED IMPORTED_TARGET GLOBAL matio)\n")
endif()
if(TARGET softshape_sim)
  string(APPEND softshape_package_dependencies
         "find_dependency(SUNDIALS COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)\n")
endif()
if(TARGET softshape_ident)
  string(APPEND softshape_package_dependencies "find_dependency(Ceres)\nfind_dependency(NLopt)\n")
endif()
if(TARGET softshape_vision)
  string(APPEND softshape_package_dependencies
         "find_dependency(OpenCV COMPONENTS core imgproc imgcodecs videoio calib3d)\n")
endif()

set(softshape_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/softshape)
install(EXPORT softshapeTargets NAMESPACE softshape:: DESTINATION ${softshape_cmake_dir}
        FILE softshapeTargets.cmake)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/softshapeConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/softshapeConfig.cmake
                              INSTALL_DESTINATION ${softshape_cmake_dir})
# 0.x: a minor version may break the API, so only the same minor version is compatible.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/softshapeConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/softshapeConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/softshapeConfigVersion.cmake
        DESTINATION ${softshape_cmake_dir})

# pkg-config: our static libraries (in a linker group: their order does not matter), then the
# shared third-party libraries without a pkg-config file of their own.
set(softshape_pc_libs " -Wl,--start-group")
foreach(target IN LISTS softshape_package_libraries)
  get_target_property(type ${target} TYPE)
  if(NOT type STREQUAL "INTERFACE_LIBRARY")
    string(APPEND softshape_pc_libs " -l${target}")
  endif()
endforeach()
string(APPEND softshape_pc_libs " -Wl,--end-group")
set(softshape_pc_private "")
if(TARGET softshape_ident)
  string(APPEND softshape_pc_private " -lceres -lnlopt")
endif()
if(TARGET softshape_sim)
  string(APPEND softshape_pc_private
         " -lsundials_cvode -lsundials_sunlinsoldense -lsundials_sunmatrixdense -lsundials_nvecserial")
endif()
if(SOFTSHAPE_HAVE_MATIO)
  string(APPEND softshape_pc_private " -lmatio")
endif()
if(TARGET softshape_vision)
  string(APPEND softshape_pc_private
         " -lopencv_calib3d -lopencv_videoio -lopencv_imgcodecs -lopencv_imgproc -lopencv_core")
endif()
string(APPEND softshape_pc_private " -lpthread")
set(softshape_pc_cflags "")
if(TARGET softshape_vision)
  foreach(dir IN LISTS SOFTSHAPE_OPENCV_INCLUDE_DIRS)
    string(APPEND softshape_pc_cflags " -I${dir}")
  endforeach()
endif()
if(SOFTSHAPE_NATIVE)
  set(softshape_pc_cflags " -march=native")
endif()
# The prefix relative to the .pc file's folder, so the installed tree works from any prefix.
string(REGEX MATCHALL "[^/]+" softshape_pc_parts "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
set(softshape_pc_prefix "\${pcfiledir}")
foreach(part IN LISTS softshape_pc_parts)
  string(APPEND softshape_pc_prefix "/..")
endforeach()
configure_file(${PROJECT_SOURCE_DIR}/cmake/softshape.pc.in ${CMAKE_CURRENT_BINARY_DIR}/softshape.pc
               @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/softshape.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

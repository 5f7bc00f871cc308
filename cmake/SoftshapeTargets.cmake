# softshape_add_module(<name> SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
# One library per module: target softshape_<name>, alias softshape::<name>.
function(softshape_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target softshape_${name})
  if(ARG_SOURCES)
    add_library(${target} ${ARG_SOURCES})
    target_include_directories(${target} PUBLIC
      $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_compile_features(${target} PUBLIC cxx_std_20)
    target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
    softshape_target_warnings(${target})
    if(SOFTSHAPE_CHECK_RUNTIME_MALLOC)
      target_compile_definitions(${target} PUBLIC SOFTSHAPE_CHECK_RUNTIME_MALLOC EIGEN_RUNTIME_NO_MALLOC)
    endif()
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE
      $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${target} INTERFACE ${ARG_DEPS})
  endif()
  add_library(softshape::${name} ALIAS ${target})
  softshape_install_library(${target} ${name})
endfunction()

# softshape_install_library(<target> <export name>): installs a library of the package and exports
# it as softshape::<export name> (docs/install.md).
function(softshape_install_library target export_name)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
  install(TARGETS ${target} EXPORT softshapeTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  set_property(GLOBAL APPEND PROPERTY SOFTSHAPE_PACKAGE_LIBRARIES ${target})
endfunction()

# softshape_add_test(<name> SOURCES ... [LIBS ...] [LABELS ...])
function(softshape_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT ARG_SOURCES)
    return()  # a globbed test folder that has no test files yet
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} softshape::testing GTest::gmock GTest::gtest_main)
  softshape_target_warnings(${name})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES LABELS "${ARG_LABELS}" ENVIRONMENT "SOFTSHAPE_DATA_DIR=${SOFTSHAPE_DATA_DIR}"
    DISCOVERY_TIMEOUT 60)
endfunction()

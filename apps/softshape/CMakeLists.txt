foreach(required dynamics model control sim experiment)
  if(NOT TARGET softshape_${required})
    message(STATUS "softshape CLI not built: module '${required}' is skipped or absent")
    return()
  endif()
endforeach()
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# Subcommands whose module is skipped in this build tree are left out.
foreach(entry cmd_run.cpp:rig cmd_emulate.cpp:twin cmd_tune.cpp:ident cmd_identify.cpp:ident cmd_track.cpp:vision cmd_view.cpp:viewer)
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 file)
  list(GET parts 1 module)
  if(NOT TARGET softshape_${module})
    list(REMOVE_ITEM app_sources ${CMAKE_CURRENT_SOURCE_DIR}/${file})
  endif()
endforeach()
add_executable(softshape ${app_sources})
# Every module library the subcommands use; a module that is skipped or absent is left out.
set(app_libs softshape::dynamics softshape::model softshape::control softshape::sim softshape::loop
    softshape::runlog softshape::experiment)
foreach(extra actuation sensing hw rt twin rig ident vision viewer)
  if(TARGET softshape_${extra})
    list(APPEND app_libs softshape::${extra})
  endif()
endforeach()
target_link_libraries(softshape PRIVATE ${app_libs} softshape::buildinfo
                      CLI11::CLI11
                      nlohmann_json::nlohmann_json fmt::fmt)
softshape_target_warnings(softshape)
if(TARGET softshape_viewer)
  target_compile_definitions(softshape PRIVATE SOFTSHAPE_HAVE_VIEWER=1)  # viewer.html, cmd_view.cpp
endif()
# CLI11 2.1 templates trip GCC 12 -Wnull-dereference false positives inside std::string.
target_compile_options(softshape PRIVATE -Wno-null-dereference)
install(TARGETS softshape RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

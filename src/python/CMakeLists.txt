# The Python module `softshape` (docs/python.md): the native part softshape._softshape (pybind11)
# and the package python/softshape/, assembled in <build>/python/softshape so that
# PYTHONPATH=<build>/python imports it, and installed into the prefix's site-packages. Built when
# Python 3 and pybind11 are found; not in sanitizer builds (the interpreter is not instrumented).
# Prefer the system interpreter (the one whose numpy and pytest scripts/setup.sh installs) over
# one earlier on PATH; -DPython3_EXECUTABLE=... chooses another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "softshape Python module not built: Python 3 development files or pybind11 missing")
  return()
endif()
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  message(STATUS "softshape Python module not built in a sanitizer build")
  return()
endif()
set(softshape_python_dir ${PROJECT_BINARY_DIR}/python/softshape)
pybind11_add_module(softshape_python MODULE bindings.cpp)
set_target_properties(softshape_python PROPERTIES OUTPUT_NAME _softshape
                      LIBRARY_OUTPUT_DIRECTORY ${softshape_python_dir})
target_link_libraries(softshape_python PRIVATE softshape::softshape)
softshape_target_warnings(softshape_python)
foreach(file __init__.py __init__.pyi)
  configure_file(${PROJECT_SOURCE_DIR}/python/softshape/${file} ${softshape_python_dir}/${file} COPYONLY)
endforeach()
file(WRITE ${softshape_python_dir}/py.typed "")
# site-packages relative to the prefix (e.g. lib/python3/dist-packages on Debian).
execute_process(COMMAND ${Python3_EXECUTABLE} -c
  "import sysconfig; print(sysconfig.get_path('platlib', vars={'base': '', 'platbase': ''}).lstrip('/'))"
  OUTPUT_VARIABLE softshape_python_site OUTPUT_STRIP_TRAILING_WHITESPACE)
set(SOFTSHAPE_PYTHON_INSTALL_DIR ${softshape_python_site} CACHE PATH
    "Where `cmake --install` puts the softshape Python package, relative to the prefix")
install(TARGETS softshape_python LIBRARY DESTINATION ${SOFTSHAPE_PYTHON_INSTALL_DIR}/softshape)
install(FILES ${softshape_python_dir}/__init__.py ${softshape_python_dir}/__init__.pyi
              ${softshape_python_dir}/py.typed
        DESTINATION ${SOFTSHAPE_PYTHON_INSTALL_DIR}/softshape)

if(SOFTSHAPE_BUILD_TESTS)
  set(SOFTSHAPE_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
endif()

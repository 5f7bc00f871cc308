# The viewer module: self-contained HTML pages of runs and experiments (docs/visualisation.md).
# three.js comes from Debian's libjs-three and is inlined into every page; without it the module
# is built but writes no page (viewer::checkAvailable() says why).
find_package(nlohmann_json REQUIRED)
find_file(SOFTSHAPE_THREE_JS three.min.js
          PATHS /usr/share/javascript/three /usr/share/javascript/three/build NO_DEFAULT_PATH)
find_file(SOFTSHAPE_ORBIT_CONTROLS_JS OrbitControls.js
          PATHS /usr/share/javascript/three/examples/js/controls NO_DEFAULT_PATH)
file(GLOB viewer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
softshape_add_module(viewer SOURCES ${viewer_sources}
  DEPS softshape::core softshape::model softshape::kinematics softshape::runlog
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(softshape_viewer PRIVATE
  SOFTSHAPE_WEB_DIR_DEFAULT="${SOFTSHAPE_DATA_DIR}/web")
if(SOFTSHAPE_THREE_JS AND SOFTSHAPE_ORBIT_CONTROLS_JS)
  target_compile_definitions(softshape_viewer PRIVATE
    SOFTSHAPE_THREE_JS="${SOFTSHAPE_THREE_JS}" SOFTSHAPE_ORBIT_CONTROLS_JS="${SOFTSHAPE_ORBIT_CONTROLS_JS}")
  message(STATUS "softshape viewer: three.js ${SOFTSHAPE_THREE_JS}")
else()
  message(STATUS "softshape viewer: three.js not found (Debian libjs-three): `softshape view` "
                 "will say so and write no page")
endif()

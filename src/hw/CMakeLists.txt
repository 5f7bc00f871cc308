# The hw module: serial ports, Dynamixel Protocol 2.0, XH430 control table, BNO055 UART, device emulators.
# Sources are globbed so that every part of the module can add files without editing this list.
file(GLOB_RECURSE hw_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
softshape_add_module(hw SOURCES ${hw_sources} DEPS softshape::core PRIVATE_DEPS Threads::Threads)

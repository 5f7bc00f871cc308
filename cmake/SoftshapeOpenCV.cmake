# OpenCV for the vision module (Debian libopencv-dev): optional. Sets SOFTSHAPE_HAVE_OPENCV and, when
# found, the OpenCV_LIBS of the components the renderer, tracker and calibration use.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs videoio calib3d)
if(OpenCV_FOUND)
  set(SOFTSHAPE_HAVE_OPENCV ON)
  # For the installed package's pkg-config file (SoftshapePackage.cmake).
  set(SOFTSHAPE_OPENCV_INCLUDE_DIRS "${OpenCV_INCLUDE_DIRS}" CACHE INTERNAL "OpenCV headers")
else()
  set(SOFTSHAPE_HAVE_OPENCV OFF)
  message(STATUS "softshape: OpenCV not found; `softshape render` and `softshape track` are not built")
endif()

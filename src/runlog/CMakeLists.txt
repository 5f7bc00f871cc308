# The runlog module: the one softshape run-log format (docs/log-format.md): Table, the column
# vocabulary, the atomic writer and the strict reader.
find_package(nlohmann_json REQUIRED)
softshape_add_module(runlog
  SOURCES table.cpp columns.cpp log.cpp mat_export.cpp
  DEPS softshape::model softshape::core nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt softshape::buildinfo)
# .mat export (mat_export.hpp) when libmatio is found (Debian libmatio-dev).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(MATIO QUIET IMPORTED_TARGET GLOBAL matio)
endif()
set(SOFTSHAPE_HAVE_MATIO ${MATIO_FOUND} CACHE INTERNAL "libmatio found: runlog writes .mat files")
if(MATIO_FOUND)
  target_link_libraries(softshape_runlog PRIVATE PkgConfig::MATIO)
  target_compile_definitions(softshape_runlog PRIVATE SOFTSHAPE_HAVE_MATIO=1)
else()
  message(STATUS "softshape: libmatio not found; `softshape export --mat` will say so")
endif()

# The runlog module: the one softshape run-log format (docs/log-format.md): Table, the column
# vocabulary, the atomic writer and the strict reader.
find_package(nlohmann_json REQUIRED)
softshape_add_module(runlog
  SOURCES table.cpp columns.cpp log.cpp
  DEPS softshape::model softshape::core nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt softshape::buildinfo)

# JSON <-> engine structs: the scenario reader and writer, the result writer, bounded parsing, and
# the one reader of input files.
add_library(ecaso_json STATIC
  input_file.cpp
  json_bounded.cpp
  json_result_writer.cpp
  json_scenario_reader.cpp
  json_scenario_writer.cpp
  geo_frame.cpp
  obstacle_paths.cpp)
target_include_directories(ecaso_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ecaso_json PUBLIC ecaso_engine nlohmann_json::nlohmann_json PRIVATE PkgConfig::GEOGRAPHICLIB)
if(COMMAND ecaso_warnings)
  ecaso_warnings(ecaso_json)
endif()

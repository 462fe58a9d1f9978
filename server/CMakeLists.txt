# The edges: JSON codec, HTTP service, sweep runner and the CLI subcommands. One binary: ecaso.
set(ECASO_OPENAPI_SOURCE ${PROJECT_SOURCE_DIR}/openapi/openapi.yaml)
set(ECASO_OPENAPI_CPP ${CMAKE_CURRENT_BINARY_DIR}/openapi_embedded.cpp)
add_custom_command(
  OUTPUT ${ECASO_OPENAPI_CPP}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${ECASO_OPENAPI_SOURCE} -DOUTPUT=${ECASO_OPENAPI_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_openapi.cmake
  DEPENDS ${ECASO_OPENAPI_SOURCE} ${CMAKE_CURRENT_SOURCE_DIR}/embed_openapi.cmake
  COMMENT "Embedding openapi/openapi.yaml")

file(GLOB ECASO_EDGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM ECASO_EDGE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(ecaso_edge STATIC ${ECASO_EDGE_SOURCES} ${ECASO_OPENAPI_CPP})
target_include_directories(ecaso_edge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ecaso_edge PUBLIC ECASO_VERSION="${PROJECT_VERSION}")
target_link_libraries(ecaso_edge PUBLIC ecaso_engine ecaso_render nlohmann_json::nlohmann_json
                                        CLI11::CLI11 PkgConfig::HTTPLIB Threads::Threads)

add_executable(ecaso main.cpp)
target_link_libraries(ecaso PRIVATE ecaso_edge)
set_target_properties(ecaso PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS ecaso RUNTIME DESTINATION bin)

# The HTTP service: routes, request decoding, problems, the mission queue and worker processes,
# sessions, metrics and the serve options. Also the session and result-size code the CLI reuses.
set(ECASO_OPENAPI_SOURCE ${PROJECT_SOURCE_DIR}/openapi/openapi.yaml)
set(ECASO_OPENAPI_CPP ${CMAKE_CURRENT_BINARY_DIR}/openapi_embedded.cpp)
add_custom_command(
  OUTPUT ${ECASO_OPENAPI_CPP}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${ECASO_OPENAPI_SOURCE} -DOUTPUT=${ECASO_OPENAPI_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_openapi.cmake
  DEPENDS ${ECASO_OPENAPI_SOURCE} ${CMAKE_CURRENT_SOURCE_DIR}/embed_openapi.cmake
  COMMENT "Embedding openapi/openapi.yaml")

add_library(ecaso_http STATIC
  base64.cpp
  content_negotiation.cpp
  http_guarded_server.cpp
  http_in_process.cpp
  http_mission_queue.cpp
  http_problem.cpp
  http_service.cpp
  http_sessions.cpp
  json_body.cpp
  live_session.cpp
  mission_budget_caps.cpp
  mission_query.cpp
  mission_worker_process.cpp
  mission_worker_protocol.cpp
  prometheus_metrics.cpp
  result_size.cpp
  safety_distance_request.cpp
  serve_options.cpp
  session_store.cpp
  step_record.cpp
  session_worker.cpp
  ${ECASO_OPENAPI_CPP})
target_include_directories(ecaso_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ecaso_http PUBLIC ECASO_VERSION="${PROJECT_VERSION}")
target_link_libraries(ecaso_http PUBLIC ecaso_json ecaso_engine ecaso_render PkgConfig::HTTPLIB PkgConfig::SQLITE3 Threads::Threads)
if(COMMAND ecaso_warnings)
  ecaso_warnings(ecaso_http)
endif()

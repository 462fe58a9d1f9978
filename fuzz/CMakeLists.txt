# libFuzzer harnesses (ECASO_FUZZ=ON, clang). scripts/fuzz builds and runs them for a bounded time.
# All four reach the HTTP room: the scenario harness checks its result-size guard too, and the
# session harness drives a live session through create, steps and patches.
foreach(harness scenario_fuzzer safety_distance_fuzzer http_request_fuzzer session_fuzzer)
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE ecaso_http)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
  ecaso_warnings(${harness})
endforeach()

# One GoogleTest executable per *_test.cpp, each linking only the rooms it tests.
include(GoogleTest)

# Helpers shared by the tests. ecaso_test_support needs nothing of ECASO; the two others are named
# by the tests that need a room: ecaso_test_scenarios reads example files through the JSON room,
# ecaso_test_http serves an HttpService in process.
add_library(ecaso_test_support STATIC support/test_files.cpp support/shell.cpp support/loopback_socket.cpp)
target_include_directories(ecaso_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(ecaso_test_support PRIVATE ECASO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                      ECASO_BINARY="$<TARGET_FILE:ecaso>")

add_library(ecaso_test_scenarios STATIC support/scenario_files.cpp)
target_link_libraries(ecaso_test_scenarios PUBLIC ecaso_test_support ecaso_engine PRIVATE ecaso_json GTest::gtest)

add_library(ecaso_test_http STATIC support/running_service.cpp)
target_link_libraries(ecaso_test_http PUBLIC ecaso_test_support ecaso_http)
target_compile_definitions(ecaso_test_http PRIVATE ECASO_BINARY="$<TARGET_FILE:ecaso>")

foreach(support ecaso_test_support ecaso_test_scenarios ecaso_test_http)
  if(COMMAND ecaso_warnings)
    ecaso_warnings(${support})
  endif()
endforeach()

# ecaso_add_test(<name> <libraries>...): tests/<name>.cpp linked with exactly those libraries.
function(ecaso_add_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ECASO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             ECASO_BINARY="$<TARGET_FILE:ecaso>")
  # Several tests run the real binary; building it first keeps every test runnable on its own.
  add_dependencies(${name} ecaso)
  ecaso_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

set(ECASO_ENGINE_SRC ${PROJECT_SOURCE_DIR}/engine/src)
set(ECASO_RENDER_SRC ${PROJECT_SOURCE_DIR}/render/src)

# Engine: the math, planners and mission loop, no JSON.
ecaso_add_test(chance_test ecaso_engine)
# The 3D collision probability and safety distances (engine/src/chance/chance3d.h).
ecaso_add_test(chance3d_test ecaso_engine)
target_include_directories(chance3d_test PRIVATE ${ECASO_ENGINE_SRC})
ecaso_add_test(direction_lean_test ecaso_engine)
ecaso_add_test(kalman_test ecaso_engine)
# Pre-flight fixes: the pad mean against recursive least squares and a chi-square band.
ecaso_add_test(preflight_fixes_test ecaso_json)
ecaso_add_test(miqp_planner_test ecaso_engine)
ecaso_add_test(obstacle_rows_test ecaso_engine)
ecaso_add_test(intruder_test ecaso_engine)
ecaso_add_test(fix_monitor_test ecaso_engine)
ecaso_add_test(risk_ledger_test ecaso_engine)
target_include_directories(risk_ledger_test PRIVATE ${ECASO_ENGINE_SRC})
ecaso_add_test(risk_budget_test ecaso_json)
target_include_directories(risk_budget_test PRIVATE ${ECASO_ENGINE_SRC})
target_include_directories(fix_monitor_test PRIVATE ${ECASO_ENGINE_SRC})
target_include_directories(intruder_test PRIVATE ${ECASO_ENGINE_SRC})
target_include_directories(obstacle_rows_test PRIVATE ${ECASO_ENGINE_SRC})
ecaso_add_test(planner_test ecaso_engine)
ecaso_add_test(qp_solver_test ecaso_engine PkgConfig::IPOPT)
ecaso_add_test(scenario_generator_test ecaso_engine)
ecaso_add_test(crowded_layouts_test ecaso_engine)
ecaso_add_test(spatial_grid_test ecaso_engine)
ecaso_add_test(controller_rules_test ecaso_engine)
ecaso_add_test(obstacle_calibration_test ecaso_engine)
ecaso_add_test(airspace_mission_test ecaso_engine)
ecaso_add_test(step_decomposition_test ecaso_engine)
ecaso_add_test(swap_plan_test ecaso_engine)
ecaso_add_test(obstacle_map_test ecaso_engine)
ecaso_add_test(obstacle_validation_test ecaso_engine)
# The shared step model of the Ipopt and Bonmin adapters, without a solver.
ecaso_add_test(step_rows_test ecaso_engine)
# The enum name tables against openapi/openapi.yaml's enum lists.
ecaso_add_test(enum_names_test ecaso_engine)
ecaso_add_test(mission_test ecaso_engine ecaso_test_scenarios)
ecaso_add_test(qp_planner_test ecaso_engine ecaso_test_scenarios)
ecaso_add_test(fleet_test ecaso_engine ecaso_test_scenarios)
# Routes around the obstacles, and the reachability check of validation.
ecaso_add_test(route_map_test ecaso_engine)
foreach(test obstacle_map_test miqp_planner_test planner_test qp_solver_test step_rows_test spatial_grid_test controller_rules_test
             step_decomposition_test swap_plan_test mission_test qp_planner_test fleet_test
             obstacle_calibration_test airspace_mission_test route_map_test)
  target_include_directories(${test} PRIVATE ${ECASO_ENGINE_SRC})
endforeach()

# Render: PNG and plots.
ecaso_add_test(legend_placement_test ecaso_render)
ecaso_add_test(render_test ecaso_render PkgConfig::LIBPNG)
ecaso_add_test(fleet_view_test ecaso_render PkgConfig::LIBPNG)
ecaso_add_test(animation_test ecaso_render PkgConfig::GIFLIB)
ecaso_add_test(replay_page_data_test ecaso_render nlohmann_json::nlohmann_json)
target_include_directories(legend_placement_test PRIVATE ${ECASO_RENDER_SRC})
target_include_directories(render_test PRIVATE ${ECASO_RENDER_SRC})

# JSON room.
ecaso_add_test(validation_test ecaso_json)
# Geodesic (a class the frame does not use) measures the frame's errors independently.
ecaso_add_test(geo_frame_test ecaso_json PkgConfig::GEOGRAPHICLIB)
ecaso_add_test(scenario_command_test ecaso_json ecaso_test_support)
# Hostile input reaches the JSON room and the result-size guard of the HTTP room.
ecaso_add_test(hostile_input_test ecaso_http ecaso_test_support)

# HTTP room.
ecaso_add_test(http_server_test ecaso_http ecaso_test_http)
ecaso_add_test(http_overload_test ecaso_http ecaso_test_http)
ecaso_add_test(live_session_test ecaso_http ecaso_test_support)
# 3D sessions against the 3D mission flown with the same fixes, bit for bit.
ecaso_add_test(live_session_3d_test ecaso_http ecaso_test_support)
target_include_directories(live_session_3d_test PRIVATE ${ECASO_ENGINE_SRC})
# Geodetic sessions against the metres GeographicLib gives, computed in the test.
ecaso_add_test(geodetic_session_test ecaso_http PkgConfig::GEOGRAPHICLIB)
# A session's step_deadline: a cut step still keeps the chance constraint (checked brute force).
ecaso_add_test(step_deadline_test ecaso_http)
# The engine's clock hook cuts a chosen solve (controller/clock_for_testing.h).
target_include_directories(step_deadline_test PRIVATE ${ECASO_ENGINE_SRC})
# The OpenAPI bounds of scenario and session fields against the readers' checks.
ecaso_add_test(openapi_bounds_test ecaso_http)
# Obstacles, waypoints and zones read and written; Geodesic measures the zones independently.
ecaso_add_test(airspace_json_test ecaso_http PkgConfig::GEOGRAPHICLIB)
ecaso_add_test(session_worker_test ecaso_http ecaso_test_http)
# The session store: its log round trip, its bound (removal) and its one-owner lock.
ecaso_add_test(session_store_test ecaso_http)
ecaso_add_test(mission_worker_protocol_test ecaso_http)

# Sweep room.
ecaso_add_test(sweep_generated_test ecaso_sweep)
ecaso_add_test(sweep_test ecaso_sweep ecaso_test_support)
ecaso_add_test(calibration_test ecaso_sweep ecaso_test_support)

# The binary end to end, and its subcommands' options in process.
ecaso_add_test(cli_test ecaso_cli ecaso_test_support nlohmann_json::nlohmann_json)
ecaso_add_test(world_regression_test ecaso_test_support)
# Three dimensions: the altitude filter, 3D missions under none, the 3D fields' errors.
ecaso_add_test(three_d_test ecaso_json ecaso_test_support)
target_include_directories(three_d_test PRIVATE ${ECASO_ENGINE_SRC})
ecaso_add_test(qp_3d_test ecaso_json ecaso_test_support)
target_include_directories(qp_3d_test PRIVATE ${ECASO_ENGINE_SRC})
# Obstacles and zones in 3D as prisms: over, under and round, the vertical row, the clearance.
ecaso_add_test(prism_3d_test ecaso_engine)
target_include_directories(prism_3d_test PRIVATE ${ECASO_ENGINE_SRC})
# The 3D chance constraint's empirical contact rate under qp, counted in continuous time.
ecaso_add_test(calibration_3d_test ecaso_engine)
target_include_directories(calibration_3d_test PRIVATE ${ECASO_ENGINE_SRC})
ecaso_add_test(cylinder_3d_test ecaso_json)
target_include_directories(cylinder_3d_test PRIVATE ${ECASO_ENGINE_SRC})
# qp in 3D: UAVs due at pads closer than their separation land one after the other.
ecaso_add_test(qp_3d_landing_test ecaso_engine)

# The replay page in headless Chromium, driven by playwright-core (npm ci) from node.
if(ECASO_BROWSER_TESTS)
  add_test(NAME replay_page_test
           COMMAND node ${PROJECT_SOURCE_DIR}/tests/replay/replay_page_test.mjs $<TARGET_FILE:ecaso>
                   ${PROJECT_SOURCE_DIR}/examples/paper-8uav.json)
  set_tests_properties(replay_page_test PROPERTIES TIMEOUT 120)
endif()

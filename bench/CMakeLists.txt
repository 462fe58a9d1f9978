# Google Benchmark suite: one binary, ecaso_bench.
add_executable(ecaso_bench
  animation_bench.cpp
  chance3d_bench.cpp
  controller_bench.cpp
  fleet_bench.cpp
  fleet_step_bench.cpp
  fleet_steps.cpp
  miqp_bench.cpp
  obstacle_map_bench.cpp
  planner_bench.cpp
  qp_library_bench.cpp
  render_bench.cpp
  route_map_bench.cpp
  session_store_bench.cpp
  swap_plan_bench.cpp)
target_include_directories(ecaso_bench PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
# planner_bench reads the examples through the JSON room.
target_link_libraries(ecaso_bench PRIVATE ecaso_engine ecaso_render ecaso_json benchmark::benchmark_main)
# session_store_bench: the live session and its store, from the HTTP room.
target_link_libraries(ecaso_bench PRIVATE ecaso_http)
target_compile_definitions(ecaso_bench PRIVATE ECASO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Clp (coinor-libclp-dev, installed with Bonmin) only for the packaged-QP comparison.
pkg_check_modules(CLP REQUIRED IMPORTED_TARGET clp)
target_link_libraries(ecaso_bench PRIVATE PkgConfig::CLP)
ecaso_warnings(ecaso_bench)

# A research tool beside the suite: whole-mission plan search for symmetric swaps.
add_executable(ecaso_swap_plan_search swap_plan_search.cpp)
target_include_directories(ecaso_swap_plan_search PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(ecaso_swap_plan_search PRIVATE ecaso_engine ecaso_json CLI11::CLI11)
ecaso_warnings(ecaso_swap_plan_search)

# The 3D chance constraint against 10^7-sample Monte Carlo (docs/method.md, "3D chance constraint").
add_executable(ecaso_chance3d_monte_carlo chance3d_monte_carlo.cpp)
target_include_directories(ecaso_chance3d_monte_carlo PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(ecaso_chance3d_monte_carlo PRIVATE ecaso_engine)
ecaso_warnings(ecaso_chance3d_monte_carlo)
# Non-cooperative traffic: intruder collisions with and without the intruder rule.
add_executable(ecaso_intruder_bench intruder_bench.cpp)
target_link_libraries(ecaso_intruder_bench PRIVATE ecaso_engine)
ecaso_warnings(ecaso_intruder_bench)
# The mission budget over noise seeds (docs/performance.md, "Mission budget").
add_executable(ecaso_risk_budget_monte_carlo risk_budget_monte_carlo.cpp)
target_link_libraries(ecaso_risk_budget_monte_carlo PRIVATE ecaso_engine ecaso_json)
ecaso_warnings(ecaso_risk_budget_monte_carlo)

# Experiment sweeps: spec, plan, the multi-process runner, CSV tables, metrics, stats and figures.
add_library(ecaso_sweep STATIC
  csv.cpp
  sweep_figures.cpp
  sweep_metrics.cpp
  sweep_runner.cpp
  sweep_spec.cpp
  sweep_stats.cpp)
target_include_directories(ecaso_sweep PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ecaso_sweep PUBLIC ecaso_json ecaso_engine ecaso_render)
if(COMMAND ecaso_warnings)
  ecaso_warnings(ecaso_sweep)
endif()

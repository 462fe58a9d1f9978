# The engine: math, filter, planners and mission loop. No I/O, no JSON. Installed as ecaso::engine.
add_library(ecaso_engine STATIC
  src/bonmin_step_minlp.cpp
  src/chance.cpp
  src/controller.cpp
  src/decomposing_planner.cpp
  src/direction_lean.cpp
  src/disjunctions.cpp
  src/dual_active_set_qp.cpp
  src/working_set_qp.cpp
  src/enum_names.cpp
  src/ipopt_planner.cpp
  src/ipopt_step_nlp.cpp
  src/kalman.cpp
  src/disjunctive_branch_and_bound.cpp
  src/miqp_planner.cpp
  src/mission.cpp
  src/paper_variants.cpp
  src/planner_common.cpp
  src/qp_planner.cpp
  src/scenario_generator.cpp
  src/solver_lock.cpp
  src/spatial_grid.cpp
  src/step_decomposition.cpp
  src/step_miqcp.cpp
  src/step_rows.cpp
  src/swap_plan.cpp
  src/validation.cpp)
add_library(ecaso::engine ALIAS ecaso_engine)
set_target_properties(ecaso_engine PROPERTIES EXPORT_NAME engine)
target_include_directories(ecaso_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The public headers use Eigen only. Boost (the Rice quantiles in chance.cpp) is header-only, so it
# is needed while building and never by a user: BUILD_INTERFACE keeps it out of the export.
target_link_libraries(ecaso_engine PUBLIC Eigen3::Eigen
                                   PRIVATE $<BUILD_INTERFACE:Boost::headers> PkgConfig::BONMIN PkgConfig::IPOPT
                                           Threads::Threads)
target_compile_definitions(ecaso_engine PUBLIC ECASO_STEP_GUARD_SCALE=${ECASO_STEP_GUARD_SCALE_VALUE})
ecaso_warnings(ecaso_engine)

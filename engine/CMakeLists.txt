# The engine: math, filter, planners and mission loop. No I/O, no JSON. Installed as ecaso::engine.
add_library(ecaso_engine STATIC
  src/airspace/route_map.cpp
  src/planners/miqp/bonmin_outcome.cpp
  src/world/build_options.cpp
  src/chance/chance.cpp
  src/chance/chance3d.cpp
  src/controller/controller.cpp
  src/controller/critical_path.cpp
  src/controller/keep_out_rule.cpp
  src/controller/intruder_rule.cpp
  src/controller/fix_monitor.cpp
  src/controller/landing_order.cpp
  src/controller/pair_requirement.cpp
  src/controller/risk_budget.cpp
  src/controller/risk_ledger.cpp
  src/controller/route_rule.cpp
  src/controller/rules.cpp
  src/controller/stall_rule.cpp
  src/controller/swap_plan_rule.cpp
  src/step/decomposing_planner.cpp
  src/chance/direction_lean.cpp
  src/planners/miqp/disjunctions.cpp
  src/solvers/dual_active_set_qp.cpp
  src/solvers/working_set_qp.cpp
  src/world/enum_names.cpp
  src/planners/nlp/ipopt_planner.cpp
  src/planners/nlp/ipopt_step_nlp.cpp
  src/estimation/kalman.cpp
  src/planners/miqp/disjunctive_branch_and_bound.cpp
  src/planners/miqp/miqp_planner.cpp
  src/world/mission.cpp
  src/chance/paper_variants.cpp
  src/step/planner_common.cpp
  src/planners/qp/qp_planner.cpp
  src/planners/qp/qp3d_planner.cpp
  src/world/scenario_generator.cpp
  src/world/stall_detector.cpp
  src/solvers/solver_lock.cpp
  src/step/spatial_grid.cpp
  src/step/step_decomposition.cpp
  src/planners/miqp/step_miqcp.cpp
  src/step/step_rows.cpp
  src/swap_plan/swap_plan.cpp
  src/world/validation.cpp
  src/airspace/obstacle_map.cpp)
add_library(ecaso::engine ALIAS ecaso_engine)
set_target_properties(ecaso_engine PROPERTIES EXPORT_NAME engine)
target_include_directories(ecaso_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The public headers use Eigen only. Boost (the Rice quantiles in chance.cpp) is header-only, so it
# is needed while building and never by a user: BUILD_INTERFACE keeps it out of the export.
target_link_libraries(ecaso_engine PUBLIC Eigen3::Eigen
                                   PRIVATE $<BUILD_INTERFACE:Boost::headers> PkgConfig::IPOPT Threads::Threads)
if(ECASO_WITH_BONMIN)
  target_sources(ecaso_engine PRIVATE src/planners/miqp/bonmin_step_minlp.cpp)
  target_link_libraries(ecaso_engine PRIVATE PkgConfig::BONMIN)
else()
  target_sources(ecaso_engine PRIVATE src/planners/miqp/bonmin_unavailable.cpp)
endif()
# Both only in the engine's own sources: a user of the library sees them through StepGuardScale()
# and HasBonmin(), never as macros of its own build.
target_compile_definitions(ecaso_engine PRIVATE ECASO_STEP_GUARD_SCALE=${ECASO_STEP_GUARD_SCALE_VALUE}
                                                ECASO_HAVE_BONMIN=$<BOOL:${ECASO_WITH_BONMIN}>)
# ecaso/version.h, from the project's version.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/ecaso/version.h @ONLY)
target_include_directories(ecaso_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>)
ecaso_warnings(ecaso_engine)

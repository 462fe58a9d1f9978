// Ipopt-backed planners (nlp, linearized, fixed-margin) and the shared slack fallback.
#include "planners/nlp/ipopt_step_nlp_internal.h"
#include "step/planners_internal.h"
#include "solvers/solver_lock.h"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>

#include <cmath>
#include <mutex>

namespace ecaso::internal {
namespace {

constexpr double kFeasibilityTolerance = kRowTolerance;  // step_rows.h
// Linear cost per metre of separation shortfall in the fallback: large against any step's
// objective (at most a few hundred m^2), so the fallback gives up distance before safety.
constexpr double kSlackPenalty = 1e4;
// The same per metre of keep-out shortfall, a hundred times a pair's. It is an exact penalty:
// wherever the rows can hold (hover meets each row whose start holds; a UAV leaving an obstacle
// meets its row by moving along n) the optimum holds them, as hard rows would, while a
// shortfall that (5) or v_max forces still leaves an answer that gets as far out as it can,
// where hard rows would fail to hover inside. And the fallback gives up separation first.
constexpr double kObstacleSlackPenalty = 1e6;

Ipopt::SmartPtr<Ipopt::IpoptApplication> MakeApplication() {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  // Options go after Initialize(""), so an ipopt.opt in the working directory cannot override them.
  app->Initialize("");
  auto options = app->Options();
  options->SetStringValue("sb", "yes");
  options->SetIntegerValue("print_level", 0);
  options->SetNumericValue("tol", 1e-8);
  options->SetNumericValue("constr_viol_tol", 1e-8);
  options->SetNumericValue("acceptable_tol", 1e-6);
  options->SetNumericValue("acceptable_constr_viol_tol", 1e-8);
  options->SetStringValue("linear_solver", "mumps");
  // MUMPS' default workspace (ten times its estimate) is allocated afresh at every factorisation
  // and costs more in page faults than these tiny factorisations take (bonmin_step_minlp.cpp sets
  // the same); Ipopt grows it again if MUMPS ever asks.
  options->SetIntegerValue("mumps_mem_percent", 5);
  return app;
}

// An application and its adapter, made and destroyed under SolverMutex(): MUMPS allocates and
// frees its shared state then too, not only in a solve, so a planner destroyed beside another
// thread's solve would corrupt it.
struct IpoptObjects {
  IpoptObjects() {
    std::lock_guard<std::mutex> lock(SolverMutex());
    app = MakeApplication();
    nlp = new StepNlp();
  }
  ~IpoptObjects() {
    std::lock_guard<std::mutex> lock(SolverMutex());
    app = nullptr;
    nlp = nullptr;
  }
  IpoptObjects(const IpoptObjects&) = delete;
  IpoptObjects& operator=(const IpoptObjects&) = delete;

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<StepNlp> nlp;
};

const char* AsString(Ipopt::SolverReturn status) {
  switch (status) {
    case Ipopt::SUCCESS: return "SUCCESS";
    case Ipopt::MAXITER_EXCEEDED: return "MAXITER_EXCEEDED";
    case Ipopt::CPUTIME_EXCEEDED: return "CPUTIME_EXCEEDED";
    case Ipopt::STOP_AT_TINY_STEP: return "STOP_AT_TINY_STEP";
    case Ipopt::STOP_AT_ACCEPTABLE_POINT: return "STOP_AT_ACCEPTABLE_POINT";
    case Ipopt::LOCAL_INFEASIBILITY: return "LOCAL_INFEASIBILITY";
    case Ipopt::USER_REQUESTED_STOP: return "USER_REQUESTED_STOP";
    case Ipopt::FEASIBLE_POINT_FOUND: return "FEASIBLE_POINT_FOUND";
    case Ipopt::DIVERGING_ITERATES: return "DIVERGING_ITERATES";
    case Ipopt::RESTORATION_FAILURE: return "RESTORATION_FAILURE";
    case Ipopt::ERROR_IN_STEP_COMPUTATION: return "ERROR_IN_STEP_COMPUTATION";
    case Ipopt::INVALID_NUMBER_DETECTED: return "INVALID_NUMBER_DETECTED";
    case Ipopt::TOO_FEW_DEGREES_OF_FREEDOM: return "TOO_FEW_DEGREES_OF_FREEDOM";
    case Ipopt::INVALID_OPTION: return "INVALID_OPTION";
    case Ipopt::OUT_OF_MEMORY: return "OUT_OF_MEMORY";
    case Ipopt::INTERNAL_ERROR: return "INTERNAL_ERROR";
    case Ipopt::UNASSIGNED: return "UNASSIGNED";
  }
  return "unknown";
}

SolverDetail IpoptDetail(Ipopt::SolverReturn status, const char* problem = nullptr) {
  std::string message = std::string("ipopt: ") + AsString(status);
  if (problem != nullptr) message += std::string(": ") + problem;
  return {static_cast<int>(status), message};
}

bool AllFinite(const std::vector<double>& values) {
  for (double v : values)
    if (!std::isfinite(v)) return false;
  return true;
}

struct IpoptRun {
  Ipopt::SolverReturn status = Ipopt::INTERNAL_ERROR;
  std::vector<Vec2> velocities;
  int iterations = 0;
  bool finite = false;
  bool clock_stop = false;  ///< stopped by the step's clock (CPU-time option or wall-clock deadline)
};

IpoptRun RunIpopt(Ipopt::IpoptApplication& app, StepNlp& nlp, const StepProblem& problem, SeparationRow row,
                  double slack_penalty, const std::vector<Vec2>& start, int max_iterations,
                  SteadyClock::time_point deadline) {
  IpoptRun run;
  nlp.Configure(&problem, row, slack_penalty, start, slack_penalty > 0.0 ? kObstacleSlackPenalty : 0.0);
  nlp.SetDeadline(deadline);
  auto options = app.Options();
  options->SetIntegerValue("max_iter", max_iterations);
  options->SetNumericValue("max_cpu_time", std::max(SecondsUntil(deadline), 1e-3));
  {
    std::lock_guard<std::mutex> lock(SolverMutex());
    app.OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(&nlp));
    auto statistics = app.Statistics();
    if (IsValid(statistics)) run.iterations = statistics->IterationCount();
  }
  run.status = nlp.solver_status();
  run.clock_stop = run.status == Ipopt::CPUTIME_EXCEEDED || (run.status == Ipopt::USER_REQUESTED_STOP && nlp.deadline_hit());
  const std::vector<double>& x = nlp.solution();
  run.finite = x.size() >= 2 * problem.uavs.size() && AllFinite(x);
  if (run.finite) {
    run.velocities.resize(problem.uavs.size());
    for (std::size_t k = 0; k < problem.uavs.size(); ++k) run.velocities[k] = Vec2(x[2 * k], x[2 * k + 1]);
  }
  return run;
}

// Interprets an Ipopt run: success or a budget stop with a feasible point is a solution.
bool AcceptRun(const IpoptRun& run, const StepProblem& problem, StepSolution& out) {
  if (!run.finite) return false;
  const bool converged = run.status == Ipopt::SUCCESS || run.status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
  const bool iteration_budget = run.status == Ipopt::MAXITER_EXCEEDED;
  const bool clock_budget = run.clock_stop;
  if (!(converged || iteration_budget || clock_budget)) return false;
  if (MaxViolation(problem, kNoGuidance, run.velocities) > kFeasibilityTolerance) return false;
  out.velocities = run.velocities;
  out.iterations += run.iterations;
  out.budget_hit = out.budget_hit || iteration_budget;
  out.wall_clock_hit = out.wall_clock_hit || clock_budget;
  out.status = converged ? SolveStatus::kOptimal : SolveStatus::kBudgetReached;
  out.detail = IpoptDetail(run.status);
  out.objective = StepObjective(problem, out.velocities);
  return true;
}

class IpoptPlanner final : public GuidedStepPlanner {
 public:
  explicit IpoptPlanner(const PlannerSettings& settings)
      : settings_(settings) {}

  // Of the guidance, only the greedy velocities: the programs hold (5), every pair's separation
  // and every keep-out row as StepProblem states them, and their answers are checked so.
  StepSolution SolveGuided(const StepProblem& problem, const StepGuidance& guidance, const SolveBudget& budget) override {
    const SteadyClock::time_point deadline = DeadlineFrom(budget);
    StepSolution solution;
    const std::vector<Vec2>& greedy = GreedyOf(problem, guidance, greedy_);
    if (problem.pairs.empty() && problem.obstacle_rows.empty()) {
      solution.velocities = greedy;
      solution.objective = StepObjective(problem, solution.velocities);
      return solution;
    }
    // The convex half-plane problem first: it is the linearized method's answer, and a feasible
    // start for the exact one (n . mu >= R implies |mu| >= R), which escapes head-on saddles.
    const IpoptRun linear = RunIpopt(*ipopt_.app, *ipopt_.nlp, problem, SeparationRow::kHalfPlane, 0.0, greedy,
                                     settings_.max_iterations, deadline);
    StepSolution linear_solution;
    const bool linear_ok = AcceptRun(linear, problem, linear_solution);
    if (settings_.method == PlannerMethod::kLinearized) {
      if (linear_ok) return linear_solution;
      return Fallback(problem, guidance, deadline, linear.iterations, linear.clock_stop);
    }
    if (linear_ok && SecondsUntil(deadline) <= 0.0) {
      linear_solution.status = SolveStatus::kBudgetReached;
      linear_solution.wall_clock_hit = true;
      return linear_solution;
    }
    const std::vector<Vec2> start = linear_ok ? linear_solution.velocities : greedy;
    const IpoptRun exact = RunIpopt(*ipopt_.app, *ipopt_.nlp, problem, SeparationRow::kExact, 0.0, start,
                                    settings_.max_iterations, deadline);
    solution.iterations = linear.iterations;
    if (AcceptRun(exact, problem, solution)) {
      // A local solver can stop at a worse point than its feasible start; keep the better one.
      if (linear_ok && linear_solution.objective < solution.objective) {
        solution.velocities = linear_solution.velocities;
        solution.objective = linear_solution.objective;
      }
      return solution;
    }
    if (linear_ok) {
      linear_solution.iterations += exact.iterations;
      linear_solution.status = SolveStatus::kBudgetReached;
      linear_solution.budget_hit = true;
      linear_solution.wall_clock_hit = linear_solution.wall_clock_hit || exact.clock_stop;
      return linear_solution;
    }
    return Fallback(problem, guidance, deadline, linear.iterations + exact.iterations,
                    linear.clock_stop || exact.clock_stop);
  }

 private:
  StepSolution Fallback(const StepProblem& problem, const StepGuidance& guidance, SteadyClock::time_point deadline,
                        int iterations_so_far, bool clock_stopped) {
    StepSolution solution = SolveWithSlackFallback(problem, guidance, settings_, SolveBudget{SecondsUntil(deadline)});
    solution.iterations += iterations_so_far;
    solution.wall_clock_hit = solution.wall_clock_hit || clock_stopped;
    return solution;
  }

  PlannerSettings settings_;
  IpoptObjects ipopt_;
  std::vector<Vec2> greedy_;  // workspace, kept between steps
};

}  // namespace

std::unique_ptr<GuidedStepPlanner> MakeIpoptPlanner(const PlannerSettings& settings) {
  return std::make_unique<IpoptPlanner>(settings);
}

StepSolution SolveWithSlackFallback(const StepProblem& problem, const StepGuidance& guidance,
                                    const PlannerSettings& settings, const SolveBudget& budget) {
  if (budget.wall_clock_seconds <= 0.0) return HoverSolution(problem, SolveStatus::kFallback, true);
  const SteadyClock::time_point deadline = DeadlineFrom(budget);
  StepSolution solution;
  solution.status = SolveStatus::kFallback;
  // One application and one adapter per thread, kept from step to step like a planner's own.
  static thread_local IpoptObjects ipopt;
  static thread_local std::vector<Vec2> greedy;
  const IpoptRun run = RunIpopt(*ipopt.app, *ipopt.nlp, problem, SeparationRow::kHalfPlane, kSlackPenalty,
                                GreedyOf(problem, guidance, greedy), std::max(settings.max_iterations, 500), deadline);
  solution.iterations = run.iterations;
  // The slacks relax separation and keep-out only; progress and speed must still hold.
  const bool usable = run.finite && MotionViolation(problem, kNoGuidance, run.velocities) <= kFeasibilityTolerance;
  solution.detail = IpoptDetail(run.status, !run.finite ? "no finite point" : usable ? nullptr : "outside (5) or (7)");
  if (usable) {
    solution.velocities = run.velocities;
  } else {
    solution.status = SolveStatus::kFailed;
    solution.velocities.assign(problem.uavs.size(), Vec2::Zero());
  }
  solution.wall_clock_hit = run.clock_stop;
  solution.objective = StepObjective(problem, solution.velocities);
  return solution;
}

}  // namespace ecaso::internal

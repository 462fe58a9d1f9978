// The paper's mixed-binary step planner, repaired (errata section 4): a convex MIQCP solved to
// proven optimality, warm-started and bounded by the linearised solution. The solver is the
// engine's disjunctive branch-and-bound (default) or Bonmin B-BB / B-OA (the paper's).
#include "planners/miqp/bonmin_step_minlp_internal.h"
#include "planners/miqp/disjunctive_branch_and_bound.h"
#include "step/planners_internal.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

namespace ecaso::internal {
namespace {

// Ipopt stops at about 1e-8 and faces are solved with a kRowTolerance back-off; a point that
// close to the feasible set is accepted as feasible (step_rows.h).
constexpr double kFeasibilityTolerance = kRowTolerance;
// Relative slack within which an answer counts as matching Bonmin's proven optimum, and the
// cutoff tolerance Bonmin itself adds.
constexpr double kProofTolerance = 1e-6;

bool AllFinite(const std::vector<Vec2>& velocities) {
  return std::all_of(velocities.begin(), velocities.end(), [](const Vec2& v) { return v.allFinite(); });
}

// Independent of the solver's own bookkeeping: (5), (7), at least one face per pair, held at
// the end of the step and, with midpoint checks, at its middle too, and every keep-out row (or
// one of its faces at both ends).
bool SatisfiesProgram(const StepProblem& problem, const std::vector<Disjunction>& disjunctions,
                      const std::vector<Vec2>& velocities) {
  if (velocities.size() != problem.uavs.size() || !AllFinite(velocities)) return false;
  for (std::size_t k = 0; k < problem.uavs.size(); ++k) {
    const PlanningUav& uav = problem.uavs[k];
    const Vec2& v = velocities[k];
    if (v.norm() > uav.v_max + kFeasibilityTolerance) return false;
    // In distance form: near a target the squared form would hide a drift of 1e-4 m as 1e-8 m^2.
    const double progress = (uav.position + v * problem.tau - uav.target).norm() - (uav.position - uav.target).norm();
    if (progress > kFeasibilityTolerance) return false;
  }
  for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
    const Vec2 mu = RelativeMean(problem, problem.pairs[i], velocities);
    const Vec2 mu_midpoint = RelativeMeanAt(problem, problem.pairs[i], velocities, 0.5);
    const Disjunction& disjunction = disjunctions[i];
    const bool some_face_holds =
        std::any_of(disjunction.normals.begin(), disjunction.normals.end(), [&](const Vec2& normal) {
          const double lowest = disjunction.rhs - kFeasibilityTolerance;
          return normal.dot(mu) >= lowest && (!problem.midpoint_checks || normal.dot(mu_midpoint) >= lowest);
        });
    if (!some_face_holds) return false;
  }
  for (std::size_t i = 0; i < problem.obstacle_rows.size(); ++i)
    if (ObstacleRowViolation(problem, i, velocities[static_cast<std::size_t>(problem.obstacle_rows[i].uav)]) >
        kFeasibilityTolerance)
      return false;
  return true;
}

double RelativeGap(double objective, double bound) {
  if (!(bound <= objective)) return 0.0;
  return (objective - bound) / std::max(std::abs(objective), 1e-9);
}

class MiqpPlanner final : public GuidedStepPlanner {
 public:
  MiqpPlanner(const PlannerSettings& settings, bool use_bonmin, BonminAlgorithm algorithm)
      : settings_(settings), use_bonmin_(use_bonmin), algorithm_(algorithm) {
    // The half-plane QP takes well under a millisecond where Ipopt took several, so even a tight
    // clock leaves Bonmin an incumbent; inscribed polygons keep it within (5) and (7).
    linearized_ = MakeHalfPlaneQpPlanner(settings);
  }

  // Of the guidance, only the greedy velocities shape miqp's own program; the warm start passes
  // it on as it is.
  StepSolution SolveGuided(const StepProblem& problem, const StepGuidance& guidance, const SolveBudget& budget) override {
    try {
      return SolveOrThrow(problem, guidance, budget);
      // SolveWithBonmin catches all Bonmin throws; what is left is allocation failure or a
      // throwing Ipopt planner, and a step must still get velocities within (5) and (7).
    } catch (const std::exception& error) {
      return HoverOnFailure(problem, error.what());
    } catch (...) {
      return HoverOnFailure(problem, "unknown exception");
    }
  }

 private:
  StepSolution HoverOnFailure(const StepProblem& problem, const char* what) const {
    StepSolution solution;
    solution.status = SolveStatus::kFailed;
    solution.detail = {use_bonmin_ ? static_cast<int>(BonminOutcome::kError) : static_cast<int>(BranchAndBoundOutcome::kNumerical),
                       std::string("miqp: ") + what};
    solution.velocities.assign(problem.uavs.size(), Vec2::Zero());
    solution.objective = StepObjective(problem, solution.velocities);
    return solution;
  }

  StepSolution SolveOrThrow(const StepProblem& problem, const StepGuidance& guidance, const SolveBudget& budget) {
    const SteadyClock::time_point deadline = DeadlineFrom(budget);
    const std::vector<Vec2>& greedy = GreedyOf(problem, guidance, greedy_);
    if (problem.pairs.empty() && problem.obstacle_rows.empty()) {
      // Without pairs the program separates by UAV, and each UAV's greedy velocity is its optimum.
      StepSolution solution;
      solution.status = SolveStatus::kOptimal;
      solution.velocities = greedy;
      solution.objective = StepObjective(problem, solution.velocities);
      return solution;
    }
    // Every constraint only removes points, so the optimum without pairs or keep-out rows bounds
    // the program from below even when Bonmin has no bound to give.
    const double greedy_bound = StepObjective(problem, greedy);

    disjunctions_.resize(problem.pairs.size());
    for (std::size_t i = 0; i < problem.pairs.size(); ++i) {
      disjunctions_[i] = settings_.separation == SeparationForm::kPaperL1
                             ? PaperL1Disjunction(problem.pairs[i])
                             : PolygonDisjunction(problem.pairs[i], settings_.faces);
    }
    miqcp_.Load(problem, disjunctions_);

    // The linearised half-plane is face 0 of the polygon (and implies the L1 form), so its
    // solution, when it has one, is a feasible incumbent.
    const StepSolution warm = linearized_->SolveGuided(problem, guidance, SolveBudget{SecondsUntil(deadline)});
    const bool have_incumbent = warm.status != SolveStatus::kFallback && warm.status != SolveStatus::kFailed &&
                                SatisfiesProgram(problem, disjunctions_, warm.velocities);
    if (have_incumbent) {
      incumbent_ = warm.velocities;
      miqcp_.SetStart(incumbent_);
    } else {
      miqcp_.SetStart(greedy);
    }
    return use_bonmin_ ? SolveWithBonminTree(problem, guidance, deadline, warm, have_incumbent, greedy_bound)
                       : SolveWithBranchAndBound(problem, guidance, deadline, warm, have_incumbent, greedy_bound);
  }

  // Bonmin on the same program from the same incumbent. Its answer passes the same independent
  // check as every other, and its proof covers only the point it returned.
  StepSolution SolveWithBonminTree(const StepProblem& problem, const StepGuidance& guidance,
                                   SteadyClock::time_point deadline, const StepSolution& warm, bool have_incumbent,
                                   double greedy_bound) {
    const double incumbent_objective =
        have_incumbent ? StepObjective(problem, incumbent_) : std::numeric_limits<double>::infinity();
    const BonminRunSettings run = BonminRunFor(deadline, have_incumbent, incumbent_objective);
    if (run.time_limit_seconds <= 0.0) {
      return AnswerWithoutBonmin(problem, warm, have_incumbent, incumbent_objective, greedy_bound);
    }
    const BonminResult result = SolveWithBonmin(miqcp_, run);

    const std::optional<double> checked = CheckedBonminObjective(problem, result);
    const bool have_candidate = checked.has_value();
    const double candidate_objective = checked.value_or(std::numeric_limits<double>::infinity());
    const bool use_candidate = have_candidate && candidate_objective <= incumbent_objective;
    const bool have_answer = have_candidate || have_incumbent;

    // Bonmin's proof covers what it returned; the incumbent inherits it only if it is as good.
    const double chosen_objective = use_candidate ? candidate_objective : incumbent_objective;
    const bool proof_covers_answer =
        result.outcome == BonminOutcome::kProvenOptimal &&
        chosen_objective <= result.objective + kProofTolerance * std::max(1.0, std::abs(result.objective));
    const bool tree_exhausted =
        result.outcome == BonminOutcome::kProvenOptimal || (result.outcome == BonminOutcome::kNothingBelowCutoff && have_incumbent);
    const bool stopped_by_limit = result.outcome == BonminOutcome::kLimitWithSolution ||
                                  result.outcome == BonminOutcome::kLimitWithoutSolution;

    if (!have_answer || !(tree_exhausted || stopped_by_limit)) {
      return FallbackAfter(problem, guidance, deadline, result.nodes, result.time_limit_hit || warm.wall_clock_hit,
                           stopped_by_limit, result.Detail().message);
    }

    StepSolution solution;
    solution.velocities = use_candidate ? candidate_ : incumbent_;
    solution.objective = StepObjective(problem, solution.velocities);
    solution.detail = result.Detail();
    solution.nodes = result.nodes;
    solution.iterations = warm.iterations + result.iterations;
    solution.wall_clock_hit = result.time_limit_hit || warm.wall_clock_hit;
    const bool proven = proof_covers_answer || (result.outcome == BonminOutcome::kNothingBelowCutoff && have_incumbent);
    if (proven) {
      solution.status = SolveStatus::kOptimal;
      solution.gap = 0.0;
    } else {
      // A limit stopped the search, or Bonmin's optimum failed the exact feasibility check and
      // the incumbent stands in for it: either way a feasible answer with a certified gap.
      solution.status = SolveStatus::kBudgetReached;
      solution.budget_hit = stopped_by_limit;
      const bool bonmin_bound_valid = std::isfinite(result.bound) && result.bound <= solution.objective;
      const double bound = bonmin_bound_valid ? std::max(result.bound, greedy_bound) : greedy_bound;
      solution.gap = RelativeGap(solution.objective, bound);
    }
    return solution;
  }

  BonminRunSettings BonminRunFor(SteadyClock::time_point deadline, bool have_incumbent,
                                 double incumbent_objective) const {
    BonminRunSettings run;
    run.algorithm = algorithm_;
    run.node_limit = settings_.node_limit;
    run.iteration_limit = settings_.tree_iteration_limit;
    run.max_iterations = settings_.max_iterations;
    run.time_limit_seconds = SecondsUntil(deadline);
    if (have_incumbent) run.cutoff = incumbent_objective;
    return run;
  }

  // The clock ran out before Bonmin could start: the incumbent, with the gap to the greedy
  // bound, or hover when there is none.
  static StepSolution AnswerWithoutBonmin(const StepProblem& problem, const StepSolution& warm, bool have_incumbent,
                                          double incumbent_objective, double greedy_bound) {
    if (!have_incumbent) return HoverSolution(problem, SolveStatus::kFallback, true);
    StepSolution solution = warm;
    solution.status = SolveStatus::kBudgetReached;
    solution.wall_clock_hit = true;
    solution.gap = RelativeGap(incumbent_objective, greedy_bound);
    return solution;
  }

  // Bonmin's point, in candidate_, and its objective if it passes the independent check;
  // nothing if Bonmin returned none or it fails.
  std::optional<double> CheckedBonminObjective(const StepProblem& problem, const BonminResult& result) {
    if (result.x.empty()) return std::nullopt;
    miqcp_.ExtractVelocities(result.x.data(), candidate_);
    if (!SatisfiesProgram(problem, disjunctions_, candidate_)) return std::nullopt;
    return StepObjective(problem, candidate_);
  }

  // The slack fallback after a solver that left no answer: the fallback's own code, and the
  // solver's verdict before it.
  StepSolution FallbackAfter(const StepProblem& problem, const StepGuidance& guidance, SteadyClock::time_point deadline,
                             int nodes, bool wall_clock_hit, bool budget_hit, const std::string& verdict) const {
    StepSolution fallback = SolveWithSlackFallback(problem, guidance, settings_, SolveBudget{SecondsUntil(deadline)});
    fallback.nodes = nodes;
    fallback.wall_clock_hit = fallback.wall_clock_hit || wall_clock_hit;
    fallback.budget_hit = fallback.budget_hit || budget_hit;
    fallback.detail.message = verdict + "; fallback " + fallback.detail.message;
    return fallback;
  }

  // The engine's own tree: the same program, the same incumbent, node bounds it certifies itself.
  StepSolution SolveWithBranchAndBound(const StepProblem& problem, const StepGuidance& guidance,
                                       SteadyClock::time_point deadline, const StepSolution& warm, bool have_incumbent,
                                       double greedy_bound) {
    const double incumbent_objective =
        have_incumbent ? StepObjective(problem, incumbent_) : std::numeric_limits<double>::infinity();
    BranchAndBoundSettings run;
    run.node_limit = settings_.node_limit;
    run.deadline = deadline;
    tree_.Solve(miqcp_, have_incumbent ? &incumbent_ : nullptr, incumbent_objective, run, tree_result_);
    const BranchAndBoundOutcome outcome = tree_result_.outcome;
    const SolverDetail detail{static_cast<int>(outcome), std::string("branch-and-bound: ") + AsString(outcome)};

    // The tree's own point is checked by the same independent test as every other answer.
    const bool use_candidate = tree_result_.improved &&
                               SatisfiesProgram(problem, disjunctions_, tree_result_.velocities) &&
                               StepObjective(problem, tree_result_.velocities) <= incumbent_objective;
    const bool have_answer = use_candidate || have_incumbent;
    const bool stopped_by_limit = outcome == BranchAndBoundOutcome::kNodeLimit;
    const bool deadline_hit = outcome == BranchAndBoundOutcome::kDeadline;
    if (!have_answer) {
      return FallbackAfter(problem, guidance, deadline, tree_result_.nodes, deadline_hit || warm.wall_clock_hit,
                           stopped_by_limit, detail.message);
    }

    StepSolution solution;
    solution.velocities = use_candidate ? tree_result_.velocities : incumbent_;
    solution.objective = StepObjective(problem, solution.velocities);
    solution.detail = detail;
    solution.nodes = tree_result_.nodes;
    solution.iterations = warm.iterations + tree_result_.qp_iterations;
    solution.wall_clock_hit = deadline_hit || warm.wall_clock_hit;
    // The tree's optimum is the answer unless the independent check refused it.
    const bool proven = outcome == BranchAndBoundOutcome::kProvenOptimal && (use_candidate || !tree_result_.improved);
    if (proven) {
      solution.status = SolveStatus::kOptimal;
      solution.gap = 0.0;
    } else {
      solution.status = SolveStatus::kBudgetReached;
      solution.budget_hit = stopped_by_limit;
      const double bound = std::isfinite(tree_result_.bound) ? std::max(tree_result_.bound, greedy_bound) : greedy_bound;
      solution.gap = RelativeGap(solution.objective, std::min(bound, solution.objective));
    }
    return solution;
  }

  PlannerSettings settings_;
  bool use_bonmin_;
  BonminAlgorithm algorithm_;
  DisjunctiveBranchAndBound tree_;
  BranchAndBoundResult tree_result_;
  std::unique_ptr<GuidedStepPlanner> linearized_;
  // Workspace kept between steps so a mission does not reallocate per step.
  StepMiqcp miqcp_;
  std::vector<Disjunction> disjunctions_;
  std::vector<Vec2> greedy_;
  std::vector<Vec2> incumbent_;
  std::vector<Vec2> candidate_;
};

}  // namespace

std::unique_ptr<GuidedStepPlanner> MakeMiqpPlanner(const PlannerSettings& settings, BonminAlgorithm algorithm) {
  return std::make_unique<MiqpPlanner>(settings, true, algorithm);
}

std::unique_ptr<GuidedStepPlanner> MakeMiqpPlanner(const PlannerSettings& settings) {
  return std::make_unique<MiqpPlanner>(settings, settings.miqp_solver == MiqpSolver::kBonmin,
                                       BonminAlgorithm::kBranchAndBound);
}

}  // namespace ecaso::internal

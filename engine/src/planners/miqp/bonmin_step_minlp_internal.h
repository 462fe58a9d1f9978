// The Bonmin adapter of the per-step mixed-binary program (StepMiqcp, step_miqcp.h): settings,
// outcome and the one entry point. Bonmin's own types stay in bonmin_step_minlp.cpp.
#pragma once

#include "step/planners_internal.h"
#include "planners/miqp/step_miqcp.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ecaso::internal {

/// Only the two algorithms that are exact on convex MINLPs. B-QG, B-Hyb, B-Ecp and B-iFP
/// return wrong "optimal" answers on this class of problem (errata section 4), so they cannot
/// be selected at all.
enum class BonminAlgorithm { kBranchAndBound, kOuterApproximation };

struct BonminRunSettings {
  BonminAlgorithm algorithm = BonminAlgorithm::kBranchAndBound;
  int node_limit = 2000;             ///< deterministic primary budget
  int iteration_limit = 0;           ///< deterministic: Ipopt iterations over the tree; 0 = none
  double time_limit_seconds = 0.5;   ///< guard; Bonmin measures it as process CPU time
  int max_iterations = 300;          ///< Ipopt iterations per node
  /// Objective of a known feasible point: nodes that cannot beat it are pruned.
  std::optional<double> cutoff;
};

enum class BonminOutcome {
  kProvenOptimal,       ///< x is optimal, proven
  kNothingBelowCutoff,  ///< the tree is exhausted: nothing beats the cutoff (infeasible without one)
  kLimitWithSolution,   ///< a limit stopped the search; x is the best solution found
  kLimitWithoutSolution,
  kError,               ///< an NLP failed or Bonmin threw; x is empty
};

const char* AsString(BonminOutcome outcome);

struct BonminResult {
  BonminOutcome outcome = BonminOutcome::kError;
  std::vector<double> x;  ///< best solution, num_variables() long, empty if none
  double objective = 0.0;
  /// Best proven lower bound on the objective; -infinity when Bonmin has none.
  double bound = 0.0;
  int nodes = 0;
  int iterations = 0;  ///< LP/NLP iterations Bonmin counted over the tree
  bool time_limit_hit = false;
  std::string error;  ///< what failed, for kError

  /// The outcome (and error) as a step's SolverDetail.
  SolverDetail Detail() const;
};

/// Solves the program with Bonmin under SolverMutex(). Never throws. Options are set in code
/// after the option files would have been read, so a bonmin.opt or ipopt.opt in the working
/// directory changes nothing.
BonminResult SolveWithBonmin(const StepMiqcp& miqcp, const BonminRunSettings& settings);

/// miqp solved by Bonmin with a chosen exact algorithm, whatever settings.miqp_solver says
/// (MakeMiqpPlanner(settings) follows it: the branch-and-bound by default, Bonmin B-BB if asked).
std::unique_ptr<GuidedStepPlanner> MakeMiqpPlanner(const PlannerSettings& settings, BonminAlgorithm algorithm);

}  // namespace ecaso::internal

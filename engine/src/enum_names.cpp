#include "ecaso/planner.h"
#include "ecaso/result.h"
#include "ecaso/scenario.h"

namespace ecaso {

const char* AsString(PlannerMethod method) {
  switch (method) {
    case PlannerMethod::kMiqp: return "miqp";
    case PlannerMethod::kNlp: return "nlp";
    case PlannerMethod::kLinearized: return "linearized";
    case PlannerMethod::kQp: return "qp";
    case PlannerMethod::kFixedMargin: return "fixed-margin";
    case PlannerMethod::kNone: return "none";
  }
  return "unknown";
}

const char* AsString(SeparationForm form) {
  return form == SeparationForm::kPaperL1 ? "paper-l1" : "polygon";
}

const char* AsString(UncertaintySource source) {
  return source == UncertaintySource::kFilter ? "filter" : "gps";
}

const char* AsString(ChanceFormula formula) {
  return formula == ChanceFormula::kPaperQ2 ? "paper-q2" : "marcum-q1";
}

const char* AsString(DirectionCorrection correction) {
  switch (correction) {
    case DirectionCorrection::kLean: return "lean";
    case DirectionCorrection::kDirectionFree: return "direction-free";
    case DirectionCorrection::kNone: return "none";
  }
  return "unknown";
}

const char* AsString(MissionStatus status) {
  switch (status) {
    case MissionStatus::kCompleted: return "completed";
    case MissionStatus::kMaxSteps: return "max_steps";
    case MissionStatus::kDeadlock: return "deadlock";
    case MissionStatus::kTimeout: return "timeout";
  }
  return "unknown";
}

const char* AsString(SolveStatus status) {
  switch (status) {
    case SolveStatus::kOptimal: return "optimal";
    case SolveStatus::kBudgetReached: return "budget_reached";
    case SolveStatus::kFallback: return "fallback";
    case SolveStatus::kFailed: return "failed";
  }
  return "unknown";
}

}  // namespace ecaso

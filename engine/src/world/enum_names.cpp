#include "ecaso/enum_names.h"

#include <array>

namespace ecaso {
namespace {

constexpr std::array<EnumName<PlannerMethod>, 6> kMethods{{{PlannerMethod::kMiqp, "miqp"},
                                                           {PlannerMethod::kNlp, "nlp"},
                                                           {PlannerMethod::kLinearized, "linearized"},
                                                           {PlannerMethod::kQp, "qp"},
                                                           {PlannerMethod::kFixedMargin, "fixed-margin"},
                                                           {PlannerMethod::kNone, "none"}}};
constexpr std::array<EnumName<SeparationForm>, 2> kSeparations{
    {{SeparationForm::kPolygon, "polygon"}, {SeparationForm::kPaperL1, "paper-l1"}}};
constexpr std::array<EnumName<MiqpSolver>, 2> kMiqpSolvers{
    {{MiqpSolver::kBranchAndBound, "branch-and-bound"}, {MiqpSolver::kBonmin, "bonmin"}}};
constexpr std::array<EnumName<UncertaintySource>, 2> kUncertainties{
    {{UncertaintySource::kGps, "gps"}, {UncertaintySource::kFilter, "filter"}}};
constexpr std::array<EnumName<ChanceFormula>, 2> kChanceFormulas{
    {{ChanceFormula::kCorrectQ1, "marcum-q1"}, {ChanceFormula::kPaperQ2, "paper-q2"}}};
constexpr std::array<EnumName<DirectionCorrection>, 3> kDirectionCorrections{
    {{DirectionCorrection::kLean, "lean"},
     {DirectionCorrection::kDirectionFree, "direction-free"},
     {DirectionCorrection::kNone, "none"}}};
constexpr std::array<EnumName<OnArrival>, 2> kOnArrivals{{{OnArrival::kLeave, "leave"}, {OnArrival::kHover, "hover"}}};
constexpr std::array<EnumName<ObstacleShape>, 2> kObstacleShapes{
    {{ObstacleShape::kPolygon, "polygon"}, {ObstacleShape::kCircle, "circle"}}};
constexpr std::array<EnumName<MissionStatus>, 4> kMissionStatuses{{{MissionStatus::kCompleted, "completed"},
                                                                   {MissionStatus::kMaxSteps, "max_steps"},
                                                                   {MissionStatus::kDeadlock, "deadlock"},
                                                                   {MissionStatus::kTimeout, "timeout"}}};
constexpr std::array<EnumName<SolveStatus>, kSolveStatusCount> kSolveStatuses{
    {{SolveStatus::kOptimal, "optimal"},
     {SolveStatus::kBudgetReached, "budget_reached"},
     {SolveStatus::kFallback, "fallback"},
     {SolveStatus::kFailed, "failed"}}};
constexpr std::array<EnumName<RequirementSource>, kRequirementSourceCount> kRequirementSources{
    {{RequirementSource::kLambda, "lambda"},
     {RequirementSource::kBodies, "bodies"},
     {RequirementSource::kMargin, "margin"},
     {RequirementSource::kDirectionLean, "direction_lean"},
     {RequirementSource::kDirectionFree, "direction_free"},
     {RequirementSource::kSingleFix, "single_fix"},
     {RequirementSource::kYoungFilter, "young_filter"}}};
constexpr std::array<EnumName<ControllerRule>, kControllerRuleCount> kControllerRules{
    {{ControllerRule::kSingleFix, "single_fix"},
     {ControllerRule::kYoungFilter, "young_filter"},
     {ControllerRule::kLandingOrder, "landing_order"},
     {ControllerRule::kCriticalPath, "critical_path"},
     {ControllerRule::kSwapLookAhead, "swap_look_ahead"},
     {ControllerRule::kSwapPlan, "swap_plan"},
     {ControllerRule::kStallRule, "stall_rule"},
     {ControllerRule::kSidesUnknown, "sides_unknown"},
     {ControllerRule::kRoundabout, "roundabout"},
     {ControllerRule::kRoute, "route"},
     {ControllerRule::kKeepOut, "keep_out"},
     {ControllerRule::kEscape, "escape"},
     {ControllerRule::kIntruder, "intruder"},
     {ControllerRule::kLostTrack, "lost_track"}}};
constexpr std::array<EnumName<BudgetShortfall>, kBudgetShortfallCount> kBudgetShortfalls{
    {{BudgetShortfall::kNone, "none"},
     {BudgetShortfall::kStartSeparation, "start_separation"},
     {BudgetShortfall::kDeadline, "deadline"},
     {BudgetShortfall::kFallback, "fallback"},
     {BudgetShortfall::kYoungFilter, "young_filter"},
     {BudgetShortfall::kPairs, "pairs"},
     {BudgetShortfall::kObstacles, "obstacles"},
     {BudgetShortfall::kIntruders, "intruders"},
     {BudgetShortfall::kExhausted, "exhausted"}}};

template <class Enum>
const char* NameIn(std::span<const EnumName<Enum>> table, Enum value) {
  for (const EnumName<Enum>& entry : table)
    if (entry.value == value) return entry.name;
  return "unknown";
}

}  // namespace

std::span<const EnumName<PlannerMethod>> NameTable(PlannerMethod) { return kMethods; }
std::span<const EnumName<SeparationForm>> NameTable(SeparationForm) { return kSeparations; }
std::span<const EnumName<MiqpSolver>> NameTable(MiqpSolver) { return kMiqpSolvers; }
std::span<const EnumName<UncertaintySource>> NameTable(UncertaintySource) { return kUncertainties; }
std::span<const EnumName<ChanceFormula>> NameTable(ChanceFormula) { return kChanceFormulas; }
std::span<const EnumName<DirectionCorrection>> NameTable(DirectionCorrection) { return kDirectionCorrections; }
std::span<const EnumName<OnArrival>> NameTable(OnArrival) { return kOnArrivals; }
std::span<const EnumName<ObstacleShape>> NameTable(ObstacleShape) { return kObstacleShapes; }
std::span<const EnumName<MissionStatus>> NameTable(MissionStatus) { return kMissionStatuses; }
std::span<const EnumName<SolveStatus>> NameTable(SolveStatus) { return kSolveStatuses; }
std::span<const EnumName<RequirementSource>> NameTable(RequirementSource) { return kRequirementSources; }
std::span<const EnumName<ControllerRule>> NameTable(ControllerRule) { return kControllerRules; }
std::span<const EnumName<BudgetShortfall>> NameTable(BudgetShortfall) { return kBudgetShortfalls; }

const char* AsString(PlannerMethod method) { return NameIn(NameTable(method), method); }
const char* AsString(SeparationForm form) { return NameIn(NameTable(form), form); }
const char* AsString(MiqpSolver solver) { return NameIn(NameTable(solver), solver); }
const char* AsString(UncertaintySource source) { return NameIn(NameTable(source), source); }
const char* AsString(ChanceFormula formula) { return NameIn(NameTable(formula), formula); }
const char* AsString(DirectionCorrection correction) { return NameIn(NameTable(correction), correction); }
const char* AsString(OnArrival on_arrival) { return NameIn(NameTable(on_arrival), on_arrival); }
const char* AsString(ObstacleShape shape) { return NameIn(NameTable(shape), shape); }
const char* AsString(MissionStatus status) { return NameIn(NameTable(status), status); }
const char* AsString(SolveStatus status) { return NameIn(NameTable(status), status); }
const char* AsString(RequirementSource source) { return NameIn(NameTable(source), source); }
const char* AsString(ControllerRule rule) { return NameIn(NameTable(rule), rule); }
const char* AsString(BudgetShortfall reason) { return NameIn(NameTable(reason), reason); }

}  // namespace ecaso

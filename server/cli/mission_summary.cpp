#include "mission_summary.h"

#include "ecaso/paper_variants.h"

#include <cstdio>
#include <string>

namespace ecaso::cli {
namespace {

std::string Fixed(double value, int digits = 2) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

// Three significant digits: ledger figures run from 1e-30 to the fleet's size.
std::string Significant(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.3g", value);
  return buffer;
}

}  // namespace

void PrintMissionSummary(std::ostream& out, const Scenario& s, const MissionResult& r) {
  const Metrics& m = r.metrics;
  std::string method = AsString(s.planner.method);
  if (s.planner.method == PlannerMethod::kMiqp) method += std::string(" + ") + AsString(s.planner.separation);
  const PaperVariants paper = PaperVariantsOf(s.planner);
  if (paper.l1_separation) method += " (the paper's L1 form, unsafe)";
  if (paper.q2_formula) method += ", the paper's Q2 formula";
  out << "mission " << r.name << ": " << AsString(r.status) << " after " << r.steps << " steps ("
      << Fixed(r.mission_time, 1) << " s)\n";
  out << "  UAVs " << s.uavs.size() << ", epsilon " << s.epsilon << ", method " << method << ", uncertainty "
      << AsString(s.planner.uncertainty)
      << (s.planner.uncertainty == UncertaintySource::kFilter
              ? std::string(" (direction correction ") + AsString(s.planner.direction_correction) + ")"
              : std::string())
      << "\n";
  out << "  safety distance " << (m.safety_distance ? Fixed(*m.safety_distance, 3) + " m" : std::string("varies by pair"))
      << ", min separation " << Fixed(m.min_separation, 3) << " m, min clearance " << Fixed(m.min_clearance, 3)
      << " m\n";
  out << "  collisions " << m.collisions << ", chance violations " << m.chance_violations << ", extra distance "
      << Fixed(m.extra_distance) << " m of " << Fixed(m.straight_distance) << " m straight\n";
  if (m.intruder_collisions)
    out << "  intruder collisions " << *m.intruder_collisions << ", min intruder separation "
        << (m.min_intruder_separation ? Fixed(*m.min_intruder_separation, 3) + " m" : std::string("none")) << "\n";
  out << "  risk ledger " << Significant(m.risk.total) << " (pairs " << Significant(m.risk.pairs) << ", obstacles "
      << Significant(m.risk.obstacles) << ", intruders " << Significant(m.risk.intruders) << "), " << m.risk.over_epsilon
      << " events over epsilon";
  if (m.risk.first_over_epsilon) out << " from t = " << Fixed(*m.risk.first_over_epsilon, 1) << " s";
  out << "\n";
  if (m.flagged_steps) out << "  fix monitor: " << *m.flagged_steps << " UAV-steps flagged\n";
  out << "  estimation RMSE: GPS " << Fixed(m.estimation_rmse.gps, 3) << " m, filter "
      << Fixed(m.estimation_rmse.filter, 3) << " m\n";
  out << "  solver: " << m.solver.solves << " solves, " << m.solver.failures << " fallbacks, "
      << m.solver.budget_hits << " budget hits, p50 " << Fixed(m.solver.p50_ms, 3) << " ms, max "
      << Fixed(m.solver.max_ms, 3) << " ms\n";
  int arrived = 0;
  int fleet = 0;
  for (const UavOutcome& u : r.uavs) {
    if (!u.cooperative) continue;
    ++fleet;
    arrived += u.arrived ? 1 : 0;
  }
  out << "  arrived " << arrived << "/" << fleet << "\n";
}

}  // namespace ecaso::cli

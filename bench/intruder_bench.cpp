// Non-cooperative traffic: the paper's 8-UAV crossing and random-32, each with one intruder
// flying straight through the fleet at v_max, over noise seeds 1 to 15, with the intruder rule and
// without it (planner.rules.intruder false: the fleet tracks the intruder but does not avoid it).
// Then the fix monitor on the same fleets without the intruder, calm and with one UAV blown off
// its line. Prints the markdown tables of docs/performance.md ("Non-cooperative traffic").
//   build/bench/ecaso_intruder_bench [--seeds N] [--undeclared (its last table only)]
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"
#include "ecaso/validation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

namespace {

using ecaso::Scenario;
using ecaso::UavSpec;
using ecaso::Vec2;

UavSpec Uav(const std::string& id, Vec2 start, Vec2 target) {
  UavSpec u;
  u.id = id;
  u.start = start;
  u.target = target;
  return u;
}

// examples/paper-8uav.json: four diagonal and four axis-aligned flights that all meet at (50, 50).
Scenario PaperCrossing(std::uint64_t seed) {
  Scenario s;
  s.name = "paper-8uav + intruder";
  s.seed = seed;
  s.uavs = {Uav("U1", {0, 0}, {100, 100}),   Uav("U2", {100, 100}, {0, 0}), Uav("U3", {100, 0}, {0, 100}),
            Uav("U4", {0, 100}, {100, 0}),   Uav("U5", {0, 50}, {100, 50}), Uav("U6", {100, 50}, {0, 50}),
            Uav("U7", {50, 0}, {50, 100}),   Uav("U8", {50, 100}, {50, 0})};
  // Through the middle at t = 12 s, while the fleet crowds it.
  UavSpec intruder = Uav("X", {-10, 60}, {110, 40});
  intruder.cooperative = false;
  s.uavs.push_back(intruder);
  return s;
}

Scenario Random32(std::uint64_t seed) {
  ecaso::GeneratorSettings g;
  g.uavs = 32;
  g.seed = seed;
  Scenario s = *ecaso::GenerateScenario(g).scenario;
  s.name = "random-32 + intruder";
  const double side = ecaso::RandomSquareSide(32);
  UavSpec intruder = Uav("X", {-10, 0.5 * side}, {side + 10, 0.5 * side});
  intruder.cooperative = false;
  s.uavs.push_back(intruder);
  s.area.reset();
  return s;
}

struct Row {
  int runs = 0, hit_runs = 0, intruder_collisions = 0, fleet_collisions = 0, completed = 0, under_1m = 0;
  std::vector<double> min_distance;
};

// A scenario the bench builds must be one Validate() accepts; otherwise say why and stop.
void RequireValid(const Scenario& s) {
  const std::vector<ecaso::FieldError> errors = ecaso::Validate(s);
  if (errors.empty()) return;
  std::fprintf(stderr, "%s: %s\n", errors[0].path.c_str(), errors[0].message.c_str());
  std::exit(1);
}

Row Fly(Scenario (*make)(std::uint64_t), int seeds, bool rule) {
  Row row;
  for (int seed = 1; seed <= seeds; ++seed) {
    Scenario s = make(static_cast<std::uint64_t>(seed));
    s.planner.rules.intruder = rule;
    s.output.trajectories = false;
    RequireValid(s);
    ecaso::MissionControl control;
    control.keep_trajectories = false;
    const ecaso::MissionResult r = ecaso::RunMission(s, control);
    ++row.runs;
    const int hits = r.metrics.intruder_collisions.value_or(0);
    row.intruder_collisions += hits;
    row.hit_runs += hits > 0;
    row.fleet_collisions += r.metrics.collisions;
    row.completed += r.status == ecaso::MissionStatus::kCompleted;
    const double d = r.metrics.min_intruder_separation.value_or(0.0);
    row.under_1m += d < 1.0;
    row.min_distance.push_back(d);
  }
  return row;
}

void Print(const char* name, const char* rule, const Row& row) {
  std::vector<double> d = row.min_distance;
  std::sort(d.begin(), d.end());
  std::printf("| %s | %s | %d / %d | %d | %d | %.2f | %.2f | %d | %d / %d |\n", name, rule, row.hit_runs, row.runs,
              row.intruder_collisions, row.under_1m, d.front(), d[d.size() / 2], row.fleet_collisions, row.completed,
              row.runs);
}

// The fix monitor on the same fleets without the intruder: flagged UAV-steps of a fleet that flies
// its commands (false alarms; a flag lasts until the window passes again) and what it flew, and with one UAV blown
// 2 m/s off its line (uavs[].wind), when it was first flagged.
void Monitor(const char* name, Scenario (*make)(std::uint64_t), int seeds) {
  long long uav_steps = 0, false_flags = 0, collisions = 0;
  double latest_flag = 0.0, extra = 0.0, time = 0.0;
  int flagged_runs = 0, completed = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    Scenario s = make(static_cast<std::uint64_t>(seed));
    s.uavs.pop_back();  // the intruder
    s.filter.fix_monitor = true;
    s.output.trajectories = false;
    ecaso::MissionControl control;
    control.keep_trajectories = false;
    const ecaso::MissionResult calm = ecaso::RunMission(s, control);
    for (const ecaso::UavOutcome& u : calm.uavs) uav_steps += static_cast<long long>(std::lround(u.arrival_time.value_or(calm.mission_time) / s.tau));
    false_flags += calm.metrics.flagged_steps.value_or(0);
    extra += calm.metrics.extra_distance;
    time += calm.mission_time;
    completed += calm.status == ecaso::MissionStatus::kCompleted;
    s.uavs[0].wind = Vec2(0.0, 2.0);
    s.max_steps = 200;
    const ecaso::MissionResult blown = ecaso::RunMission(s, control);
    collisions += blown.metrics.collisions;
    if (blown.uavs[0].first_flagged) {
      ++flagged_runs;
      latest_flag = std::max(latest_flag, *blown.uavs[0].first_flagged);
    }
  }
  std::printf("| %s | %lld | %lld (%.2g) | %.1f | %.2f | %d / %d | %d / %d | %.0f s | %lld |\n", name, uav_steps, false_flags,
              static_cast<double>(false_flags) / static_cast<double>(uav_steps), extra / seeds, time / seeds, completed, seeds,
              flagged_runs, seeds, latest_flag, collisions);
}

// The same intruder runs with the intruder not declared: a UAV the controller believes cooperative
// whose link is lost (uavs[].lost_link), so that the world flies it on the intruder's path whatever
// its commands. Its commands agree with that path until the fleet asks it to give way: the table
// counts from its first command at least kIgnored off its path (a deviation one fix can show
// against 1 m of GPS noise) to its first flag, its collisions with the fleet (and those before its
// flag) and (the largest) its estimate's error at the start of the step one began in, the flags of
// the others (false alarms), and what the fleet flew: the others' extra distance, the mission time.
// With the monitor off, a fleet that never learns.
constexpr double kIgnored = 1.0;  // m/s

void Undeclared(const char* name, Scenario (*make)(std::uint64_t), int seeds, bool monitor) {
  int asked_runs = 0, flagged_runs = 0, hit_runs = 0, hits = 0, hits_before_flag = 0, other_collisions = 0, completed = 0;
  long long false_flags = 0;
  std::vector<int> lag;
  double worst_error = 0.0, extra = 0.0, time = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    Scenario s = make(static_cast<std::uint64_t>(seed));
    UavSpec& lost = s.uavs.back();
    lost.cooperative = true;
    lost.lost_link = true;
    s.filter.fix_monitor = monitor;
    s.output.trajectories = false;
    RequireValid(s);
    ecaso::MissionControl control;
    control.keep_trajectories = true;  // its commands against its flight
    const ecaso::MissionResult r = ecaso::RunMission(s, control);
    const ecaso::Trajectory& path = r.trajectories.back();
    std::optional<double> first_ignored;
    for (std::size_t t = 0; t + 1 < path.t.size() && !first_ignored; ++t)
      if ((path.velocity[t] - (path.true_pos[t + 1] - path.true_pos[t]) / s.tau).norm() >= kIgnored) first_ignored = path.t[t];
    asked_runs += first_ignored.has_value();
    int with_it = 0;
    const std::optional<double>& flagged_at = r.uavs.back().first_flagged;
    for (const ecaso::CollisionEvent& e : r.collision_events) {
      if (e.a != lost.id && e.b != lost.id) continue;
      ++with_it;
      hits_before_flag += !flagged_at || e.t < *flagged_at;
      const auto step = static_cast<std::size_t>(std::floor(e.t / s.tau - 1e-9));
      if (step < path.estimate.size()) worst_error = std::max(worst_error, (path.estimate[step] - path.true_pos[step]).norm());
    }
    hits += with_it;
    hit_runs += with_it > 0;
    other_collisions += r.metrics.collisions - with_it;
    completed += r.status == ecaso::MissionStatus::kCompleted;
    const ecaso::UavOutcome& outcome = r.uavs.back();
    if (outcome.first_flagged) {
      ++flagged_runs;
      if (first_ignored) lag.push_back(static_cast<int>(std::lround((*outcome.first_flagged - *first_ignored) / s.tau)));
    }
    for (std::size_t k = 0; k + 1 < r.uavs.size(); ++k) {
      false_flags += r.uavs[k].flagged_steps;
      extra += r.uavs[k].extra_distance;
    }
    time += r.mission_time;
  }
  std::sort(lag.begin(), lag.end());
  char lags[64] = "-";
  if (!lag.empty()) std::snprintf(lags, sizeof lags, "%d / %d / %d", lag.front(), lag[lag.size() / 2], lag.back());
  std::printf("| %s | %s | %d / %d | %d / %d | %s | %d / %d | %d (%d) | %.2f | %lld | %d | %.1f | %.2f | %d / %d |\n", name,
              monitor ? "on" : "off", asked_runs, seeds, flagged_runs, seeds, lags, hit_runs, seeds, hits, hits_before_flag, worst_error,
              false_flags, other_collisions, extra / seeds, time / seeds, completed, seeds);
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 15;
  bool undeclared_only = false;
  for (int i = 1; i < argc; ++i) {
    if (i + 1 < argc && std::strcmp(argv[i], "--seeds") == 0) seeds = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--undeclared") == 0) undeclared_only = true;
  }
  if (!undeclared_only) {
    std::printf("| fleet | intruder rule | runs with an intruder collision | intruder collisions | runs under 1 m | "
                "least distance, m | median least distance, m | fleet collisions | completed |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    Print("paper-8 crossing", "on", Fly(PaperCrossing, seeds, true));
    Print("paper-8 crossing", "off", Fly(PaperCrossing, seeds, false));
    Print("random-32", "on", Fly(Random32, seeds, true));
    Print("random-32", "off", Fly(Random32, seeds, false));
    std::printf("\n| fleet (fix monitor on) | UAV-steps | flagged UAV-steps, no fault (share) | mean extra distance, no fault, m | "
                "mean mission time, no fault, s | completed, no fault | runs with the blown UAV flagged | latest first flag | "
                "collisions with a UAV blown |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    Monitor("paper-8 crossing", PaperCrossing, seeds);
    Monitor("random-32", Random32, seeds);
    std::printf("\n");
  }
  std::printf("| fleet, intruder not declared (lost link) | fix monitor | runs it ignores a command | runs flagged | "
              "steps from its first ignored command to its flag: least / median / most | runs with a collision with it | "
              "collisions with it (before its flag) | its estimate error where one began, m | flagged UAV-steps of the others | other collisions | "
              "mean extra distance of the others, m | mean mission time, s | completed |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  Undeclared("paper-8 crossing", PaperCrossing, seeds, false);
  Undeclared("paper-8 crossing", PaperCrossing, seeds, true);
  Undeclared("random-32", Random32, seeds, false);
  Undeclared("random-32", Random32, seeds, true);
  return 0;
}

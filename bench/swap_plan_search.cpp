// Whether a fleet has a noise-free whole-mission plan in N whole steps that keeps every pair at
// least a separation apart at every instant (issue 9, circle-K). A research tool, not the
// planner: qp plans one step at a time and does not use it.
//
// The variables are every UAV's positions at t = 1 .. N-1 (starts and targets fixed; straight
// flight within a step). Adam minimises the squared shortfalls of each step's length below
// `speed` x tau and of each pair's closest approach within each step (closed form) below the
// separation. Every 200 iterations the iterate is projected onto the speed limit and checked
// exactly, pair by pair and step by step; the best plan that passes is kept. A plan that passes
// proves that one exists; none found proves nothing.
//
//   build/ecaso scenario circle --uavs 64 > circle-64.json
//   build/bench/ecaso_swap_plan_search circle-64.json --steps 31 --speed 4.95 --offset 25
//       --separation 3.74 --separation 4.0 --separation 4.24 --plan plan.json   (one line)
//
// With --offset p (m) every UAV starts the search on a circular arc that passes p to the right of
// its straight line's midpoint, at constant speed; --odd-offset gives odd UAVs another arc (two
// lanes), and --from starts from a plan it wrote before. Each --separation (m) runs --iterations
// from the last one's best plan.
#include "json_codec.h"

#include <CLI/CLI.hpp>
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <vector>

namespace {

using ecaso::Vec2;

// positions[t * K + k]: UAV k at t = 0 .. N, m.
struct Plan {
  int uavs = 0;
  int steps = 0;
  std::vector<Vec2> positions;
  Vec2& At(int t, int k) { return positions[static_cast<std::size_t>(t * uavs + k)]; }
  const Vec2& At(int t, int k) const { return positions[static_cast<std::size_t>(t * uavs + k)]; }
};

// Closest approach of two straight flights within a step: d0 and d1 are a - b at its start and
// end, m. Returns the distance and writes where it falls, s in [0, 1].
double ClosestApproach(const Vec2& d0, const Vec2& d1, double& s) {
  const Vec2 change = d1 - d0;
  const double squared = change.squaredNorm();
  s = squared > 1e-18 ? std::clamp(-d0.dot(change) / squared, 0.0, 1.0) : 0.0;
  return (d0 + s * change).norm();
}

struct Check {
  double least_separation = 0.0;  ///< m, over every pair and instant
  double longest_step = 0.0;      ///< m
};

Check Exact(const Plan& plan) {
  Check check{std::numeric_limits<double>::infinity(), 0.0};
  for (int t = 0; t < plan.steps; ++t)
    for (int a = 0; a < plan.uavs; ++a) {
      check.longest_step = std::max(check.longest_step, (plan.At(t + 1, a) - plan.At(t, a)).norm());
      for (int b = a + 1; b < plan.uavs; ++b) {
        double s = 0.0;
        const double d = ClosestApproach(plan.At(t, a) - plan.At(t, b), plan.At(t + 1, a) - plan.At(t + 1, b), s);
        check.least_separation = std::min(check.least_separation, d);
      }
    }
  return check;
}

// The penalty's gradient with respect to every position (the fixed ends get one too; it is not
// applied). Pairs farther apart than `cull` at both ends of a step cannot fall short in it.
void PenaltyGradient(const Plan& plan, double separation, double step_limit, double speed_weight,
                     std::vector<Vec2>& gradient) {
  std::fill(gradient.begin(), gradient.end(), Vec2::Zero());
  const double cull = separation + 2.0 * step_limit + 0.5;
  const auto g = [&](int t, int k) -> Vec2& { return gradient[static_cast<std::size_t>(t * plan.uavs + k)]; };
  for (int t = 0; t < plan.steps; ++t)
    for (int a = 0; a < plan.uavs; ++a) {
      const Vec2 step = plan.At(t + 1, a) - plan.At(t, a);
      const double length = step.norm();
      if (length > step_limit) {
        const Vec2 push = 2.0 * speed_weight * (length - step_limit) / length * step;
        g(t + 1, a) += push;
        g(t, a) -= push;
      }
      for (int b = a + 1; b < plan.uavs; ++b) {
        const Vec2 d0 = plan.At(t, a) - plan.At(t, b), d1 = plan.At(t + 1, a) - plan.At(t + 1, b);
        if (d0.norm() > cull && d1.norm() > cull) continue;
        double s = 0.0;
        const double d = ClosestApproach(d0, d1, s);
        if (d >= separation) continue;
        const Vec2 away = d > 1e-9 ? Vec2((d0 + s * (d1 - d0)) / d) : Vec2::UnitX();
        const Vec2 pull = -2.0 * (separation - d) * away;
        g(t, a) += (1.0 - s) * pull;
        g(t, b) -= (1.0 - s) * pull;
        g(t + 1, a) += s * pull;
        g(t + 1, b) -= s * pull;
      }
    }
}

// Shortens every step longer than the limit, moving only free positions, until none is.
void ProjectOntoSpeed(Plan& plan, double step_limit) {
  for (int sweep = 0; sweep < 20000; ++sweep) {
    bool changed = false;
    for (int k = 0; k < plan.uavs; ++k)
      for (int t = 0; t < plan.steps; ++t) {
        Vec2& from = plan.At(t, k);
        Vec2& to = plan.At(t + 1, k);
        const Vec2 step = to - from;
        const double excess = step.norm() - step_limit;
        if (excess <= 0.0) continue;
        changed = true;
        const Vec2 along = step.normalized();
        const bool from_free = t > 0, to_free = t + 1 < plan.steps;
        if (from_free && to_free) {
          from += 0.5 * excess * along;
          to -= 0.5 * excess * along;
        } else if (from_free) {
          from += excess * along;
        } else if (to_free) {
          to -= excess * along;
        }
      }
    if (!changed) return;
  }
}

// A circular arc from start to target through the point `offset` to the right of the chord's
// midpoint, flown at constant speed over the plan's steps (offset 0: the straight line).
void ArcStart(Plan& plan, int k, const Vec2& start, const Vec2& target, double offset) {
  const Vec2 chord = target - start;
  const double half = 0.5 * chord.norm();
  const Vec2 along = chord / (2.0 * half), right(along.y(), -along.x());
  const Vec2 middle = 0.5 * (start + target);
  for (int t = 0; t <= plan.steps; ++t) {
    const double f = static_cast<double>(t) / plan.steps;
    if (offset <= 0.0) {
      plan.At(t, k) = start + f * chord;
      continue;
    }
    const double radius = (half * half + offset * offset) / (2.0 * offset);
    const Vec2 centre = middle - (radius - offset) * right;
    const double first = std::atan2((start - centre).y(), (start - centre).x());
    // Bulging to the right, the arc runs anticlockwise about its centre: the minor arc while the
    // offset is under half the chord (the centre on the left), the major one beyond.
    const double minor = 2.0 * std::asin(std::min(1.0, half / radius));
    const double angle = first + f * (offset > half ? 2.0 * M_PI - minor : minor);
    plan.At(t, k) = centre + radius * Vec2(std::cos(angle), std::sin(angle));
  }
  plan.At(0, k) = start;
  plan.At(plan.steps, k) = target;
}

Plan Search(Plan plan, double separation, double step_limit, int iterations, Check& best_check) {
  const std::size_t size = plan.positions.size();
  std::vector<Vec2> gradient(size), first(size, Vec2::Zero()), second(size, Vec2::Zero());
  Plan best = plan;
  best_check = {-1.0, 0.0};
  // Aim a little over the separation, and a little under the speed, so that the optimum lands
  // on the right side of both.
  const double aim = separation + 0.01, limit = step_limit - 0.003;
  for (int iteration = 1; iteration <= iterations; ++iteration) {
    const double progress = static_cast<double>(iteration) / iterations;
    const double rate = 0.002 + 0.05 * (1.0 + std::cos(M_PI * progress));
    PenaltyGradient(plan, aim, limit, 10.0 * std::pow(100.0, progress), gradient);
    const double first_correction = 1.0 - std::pow(0.9, iteration), second_correction = 1.0 - std::pow(0.999, iteration);
    for (int t = 1; t < plan.steps; ++t)
      for (int k = 0; k < plan.uavs; ++k) {
        const std::size_t i = static_cast<std::size_t>(t * plan.uavs + k);
        first[i] = 0.9 * first[i] + 0.1 * gradient[i];
        second[i] = 0.999 * second[i] + 0.001 * gradient[i].cwiseProduct(gradient[i]);
        const Vec2 scale = (second[i] / second_correction).cwiseSqrt().array() + 1e-8;
        plan.positions[i] -= rate * (first[i] / first_correction).cwiseQuotient(scale);
      }
    if (iteration % 200 != 0 && iteration != iterations) continue;
    Plan projected = plan;
    ProjectOntoSpeed(projected, step_limit - 1e-9);
    const Check check = Exact(projected);
    if (check.longest_step <= step_limit + 1e-9 && check.least_separation > best_check.least_separation) {
      best_check = check;
      best = projected;
    }
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Search a noise-free whole-mission plan that keeps every pair apart (issue 9)"};
  std::string scenario_path, plan_path;
  int steps = 0, iterations = 4000;
  double speed = 0.0, offset = 0.0, odd_offset = -1.0;
  std::vector<double> separations;
  app.add_option("scenario", scenario_path, "Scenario JSON (its starts, targets and tau)")->required();
  app.add_option("--steps", steps, "Whole steps the plan may take")->required()->check(CLI::Range(1, 100000));
  app.add_option("--speed", speed, "Plan speed limit, m/s (default: the fleet's least v_max)")->check(CLI::PositiveNumber);
  app.add_option("--offset", offset, "Start arcs pass this far right of each chord's midpoint, m")->check(CLI::NonNegativeNumber);
  app.add_option("--odd-offset", odd_offset, "The same for odd UAVs (default: --offset)")->check(CLI::NonNegativeNumber);
  app.add_option("--separation", separations, "Separation to search for, m; repeat for a warm-started ladder")
      ->required()->check(CLI::PositiveNumber);
  app.add_option("--iterations", iterations, "Adam iterations per separation")->check(CLI::Range(200, 10000000));
  app.add_option("--plan", plan_path, "Write the best plan of the last separation here (JSON)");
  std::string from_path;
  app.add_option("--from", from_path, "Start from a plan this tool wrote (same fleet and steps) instead of the arcs");
  CLI11_PARSE(app, argc, argv);

  std::ifstream in(scenario_path);
  std::stringstream text;
  text << in.rdbuf();
  const ecaso::json::ScenarioParse parsed = ecaso::json::ParseScenarioText(text.str());
  if (!parsed.scenario) {
    for (const ecaso::FieldError& e : parsed.errors) std::cerr << "error: " << e.message << "\n";
    return 2;
  }
  const ecaso::Scenario& scenario = *parsed.scenario;
  Plan plan;
  plan.uavs = static_cast<int>(scenario.uavs.size());
  plan.steps = steps;
  plan.positions.assign(static_cast<std::size_t>((steps + 1) * plan.uavs), Vec2::Zero());
  double least_v_max = std::numeric_limits<double>::infinity();
  for (int k = 0; k < plan.uavs; ++k) {
    const ecaso::UavSpec& u = scenario.uavs[static_cast<std::size_t>(k)];
    least_v_max = std::min(least_v_max, u.v_max);
    ArcStart(plan, k, u.start, u.target, k % 2 == 1 && odd_offset >= 0.0 ? odd_offset : offset);
  }
  if (!from_path.empty()) {
    std::ifstream from(from_path);
    const nlohmann::json saved = nlohmann::json::parse(from, nullptr, false);
    if (saved.is_discarded() || saved.value("steps", -1) != steps || !saved.contains("uavs") ||
        saved["uavs"].size() != scenario.uavs.size()) {
      std::cerr << "error: --from: " << from_path << " is not a plan of this fleet in " << steps << " steps\n";
      return 2;
    }
    try {
      for (int k = 0; k < plan.uavs; ++k)
        for (int t = 0; t <= steps; ++t) {
          const nlohmann::json& p = saved["uavs"].at(static_cast<std::size_t>(k)).at("positions").at(static_cast<std::size_t>(t));
          plan.At(t, k) = Vec2(p.at(0).get<double>(), p.at(1).get<double>());
        }
    } catch (const nlohmann::json::exception& e) {
      std::cerr << "error: --from: " << from_path << ": " << e.what() << "\n";
      return 2;
    }
  }
  const double step_limit = (speed > 0.0 ? speed : least_v_max) * scenario.tau;
  Check check;
  for (const double separation : separations) {
    const auto begin = std::chrono::steady_clock::now();
    plan = Search(plan, separation, step_limit, iterations, check);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    std::cout << "steps " << steps << "  separation sought " << separation << " m  found "
              << (check.least_separation < 0.0 ? 0.0 : check.least_separation) << " m  longest step "
              << check.longest_step << " m (limit " << step_limit << ")  " << seconds << " s\n";
  }
  if (!plan_path.empty()) {
    nlohmann::ordered_json out;
    out["steps"] = steps;
    out["tau"] = scenario.tau;
    out["least_separation"] = check.least_separation;
    out["longest_step"] = check.longest_step;
    nlohmann::ordered_json paths = nlohmann::ordered_json::array();
    for (int k = 0; k < plan.uavs; ++k) {
      nlohmann::ordered_json path = nlohmann::ordered_json::array();
      for (int t = 0; t <= steps; ++t) path.push_back({plan.At(t, k).x(), plan.At(t, k).y()});
      paths.push_back({{"id", scenario.uavs[static_cast<std::size_t>(k)].id}, {"positions", std::move(path)}});
    }
    out["uavs"] = std::move(paths);
    std::ofstream(plan_path) << out.dump(1) << "\n";
  }
  return 0;
}

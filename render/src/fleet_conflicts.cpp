// Near misses of the flown trajectories: pairs closer than their required distance.
#include "ecaso/chance.h"
#include "ecaso/render/fleet_view.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>
#include <unordered_map>

namespace ecaso::render {
namespace {

struct Present {
  std::size_t spec;        // into scenario.uavs
  std::size_t trajectory;  // into result.trajectories
  const Trajectory* path;
};

struct Episode {
  int last_step = -1;
  int best_step = -1;
  double best_distance = 0.0;
  double required = 0.0;
};

}  // namespace

double RequiredDistance(const Scenario& scenario, const UavSpec& a, const UavSpec& b) {
  const double d_th = a.radius + b.radius;
  const auto at = [&](double s) {
    if (!(scenario.epsilon > 0.0 && scenario.epsilon < 1.0) || !(s > 0.0) || !std::isfinite(s) || !(d_th > 0.0)) {
      return d_th;
    }
    const SafetyDistance safety = ComputeSafetyDistance(scenario.epsilon, s, d_th);
    return std::max(safety.has_root ? safety.lambda : 0.0, d_th);
  };
  const double horizontal = at(std::hypot(a.sigma, b.sigma));
  if (scenario.dimensions != 3) return horizontal;
  return std::max(horizontal, at(std::hypot(a.SigmaVertical(), b.SigmaVertical())));
}

void ForEachClosePair(const Scenario& scenario, const MissionResult& result, const ClosePairVisitor& visit) {
  std::unordered_map<std::string, std::size_t> spec_of;
  for (std::size_t k = 0; k < scenario.uavs.size(); ++k) spec_of.emplace(scenario.uavs[k].id, k);
  std::vector<Present> present;
  std::size_t steps = 0;
  for (std::size_t k = 0; k < result.trajectories.size(); ++k) {
    const Trajectory& trajectory = result.trajectories[k];
    const auto found = spec_of.find(trajectory.id);
    if (found == spec_of.end() || trajectory.true_pos.empty()) continue;
    present.push_back({found->second, k, &trajectory});
    steps = std::max(steps, trajectory.true_pos.size());
  }
  const std::size_t n = present.size();
  if (n < 2) return;

  // Required distances per distinct (sigma, radius, vertical sigma) pair of specs; fleets have few.
  std::map<std::array<double, 6>, double> required_cache;
  const auto required_of = [&](const UavSpec& a, const UavSpec& b) {
    std::array<double, 6> key = {a.sigma, a.radius, a.SigmaVertical(), b.sigma, b.radius, b.SigmaVertical()};
    if (std::tie(key[0], key[1], key[2]) > std::tie(key[3], key[4], key[5])) {
      key = {b.sigma, b.radius, b.SigmaVertical(), a.sigma, a.radius, a.SigmaVertical()};
    }
    const auto [it, inserted] = required_cache.try_emplace(key, 0.0);
    if (inserted) it->second = RequiredDistance(scenario, a, b);
    return it->second;
  };
  UavSpec widest;
  widest.sigma = 0.0;
  widest.radius = 0.0;
  widest.sigma_vertical = 0.0;
  for (const Present& p : present) {
    widest.sigma = std::max(widest.sigma, scenario.uavs[p.spec].sigma);
    widest.radius = std::max(widest.radius, scenario.uavs[p.spec].radius);
    widest.sigma_vertical = std::max(*widest.sigma_vertical, scenario.uavs[p.spec].SigmaVertical());
  }
  // In 3D the distance is 3D: never less than the horizontal one, so the plane's grid finds them all.
  const bool three_d = scenario.dimensions == 3;
  const auto z_at = [&](const Present& p, std::size_t step) {
    return three_d && step < p.path->true_z.size() ? p.path->true_z[step] : 0.0;
  };
  const double cell = required_of(widest, widest);
  if (!(cell > 0.0) || !std::isfinite(cell)) return;

  std::vector<std::pair<std::uint64_t, std::size_t>> cells;  // (cell key, present index), sorted
  const auto cell_key = [](std::int64_t cx, std::int64_t cy) {
    return (static_cast<std::uint64_t>(cx) << 32) ^ static_cast<std::uint64_t>(static_cast<std::uint32_t>(cy));
  };
  struct Hit {
    std::size_t a, b;
    double distance, required;
  };
  std::vector<Hit> hits;
  for (std::size_t step = 0; step < steps; ++step) {
    cells.clear();
    hits.clear();
    for (std::size_t k = 0; k < n; ++k) {
      const std::vector<Vec2>& positions = present[k].path->true_pos;
      if (step >= positions.size() || !positions[step].allFinite()) continue;
      const auto cx = static_cast<std::int64_t>(std::floor(positions[step].x() / cell));
      const auto cy = static_cast<std::int64_t>(std::floor(positions[step].y() / cell));
      cells.emplace_back(cell_key(cx, cy), k);
    }
    std::sort(cells.begin(), cells.end());
    for (const auto& [key, i] : cells) {
      const Vec2& pi = present[i].path->true_pos[step];
      const auto cx = static_cast<std::int64_t>(std::floor(pi.x() / cell));
      const auto cy = static_cast<std::int64_t>(std::floor(pi.y() / cell));
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        for (std::int64_t dy = -1; dy <= 1; ++dy) {
          const std::uint64_t neighbour = cell_key(cx + dx, cy + dy);
          auto it = std::lower_bound(cells.begin(), cells.end(), std::make_pair(neighbour, std::size_t{0}));
          for (; it != cells.end() && it->first == neighbour; ++it) {
            const std::size_t j = it->second;
            if (j <= i) continue;
            const Vec2 horizontal = present[j].path->true_pos[step] - pi;
            const double distance =
                three_d ? std::hypot(horizontal.norm(), z_at(present[j], step) - z_at(present[i], step))
                        : horizontal.norm();
            const double required = required_of(scenario.uavs[present[i].spec], scenario.uavs[present[j].spec]);
            if (distance < required) hits.push_back({present[i].trajectory, present[j].trajectory, distance, required});
          }
        }
      }
    }
    // In trajectory order, so that callers see the same sequence whatever the grid.
    std::sort(hits.begin(), hits.end(), [](const Hit& x, const Hit& y) { return std::tie(x.a, x.b) < std::tie(y.a, y.b); });
    for (const Hit& hit : hits) visit(step, hit.a, hit.b, hit.distance, hit.required);
  }
}

NearMisses FindNearMisses(const Scenario& scenario, const MissionResult& result) {
  NearMisses out;
  struct Closed {
    std::size_t a, b;
    Episode episode;
  };
  std::map<std::pair<std::size_t, std::size_t>, Episode> open;
  std::vector<Closed> closed;
  std::size_t closed_count = 0;
  // A fleet flown without avoidance can close far more episodes than are drawn: keep a bounded
  // number (the earliest to close), count them all.
  const auto close_episode = [&](std::size_t a, std::size_t b, const Episode& episode) {
    ++closed_count;
    if (closed.size() < 2 * kMaxNearMisses) closed.push_back({a, b, episode});
  };
  ForEachClosePair(scenario, result,
                   [&](std::size_t step, std::size_t a, std::size_t b, double distance, double required) {
                     Episode& episode = open[{a, b}];
                     if (episode.last_step >= 0 && episode.last_step + 1 != static_cast<int>(step)) {
                       close_episode(a, b, episode);
                       episode = Episode{};
                     }
                     if (episode.best_step < 0 || distance < episode.best_distance) {
                       episode.best_step = static_cast<int>(step);
                       episode.best_distance = distance;
                     }
                     episode.required = required;
                     episode.last_step = static_cast<int>(step);
                   });
  for (const auto& [pair, episode] : open) close_episode(pair.first, pair.second, episode);

  out.count = closed_count;
  out.events.reserve(closed.size());
  for (const Closed& c : closed) {
    const Trajectory& a = result.trajectories[c.a];
    const Trajectory& b = result.trajectories[c.b];
    const auto step = static_cast<std::size_t>(c.episode.best_step);
    NearMiss miss;
    miss.a = a.id;
    miss.b = b.id;
    miss.t = step < a.t.size() ? a.t[step] : static_cast<double>(step) * scenario.tau;
    miss.position_a = a.true_pos[step];
    miss.position_b = b.true_pos[step];
    miss.distance = c.episode.best_distance;
    miss.required = c.episode.required;
    out.events.push_back(std::move(miss));
  }
  std::sort(out.events.begin(), out.events.end(), [](const NearMiss& x, const NearMiss& y) {
    return std::tie(x.t, x.a, x.b) < std::tie(y.t, y.a, y.b);
  });
  if (out.events.size() > kMaxNearMisses) out.events.resize(kMaxNearMisses);
  return out;
}

}  // namespace ecaso::render

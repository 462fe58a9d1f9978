#include "controller/keep_out_rule.h"

#include "step/planners_internal.h"

#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <cmath>

namespace ecaso::internal {
namespace {

// Two nearest points closer than this are one row: a convex corner is the nearest point of both
// of its edges.
constexpr double kSamePoint = 1e-9;

// The row of a UAV inside an obstacle's keep-out region: out along `out` by kEscapeShare of its
// speed this step, and the escape's direction.
void PushEscapeRow(StepProblem& problem, KeepOutOutcome& outcome, int index, int obstacle, const Vec2& out, const Vec2& p,
                   double v_max, double tau) {
  ObstacleRow row;
  row.uav = index;
  row.obstacle = obstacle;
  row.normal = out;
  row.offset = out.dot(p) + kEscapeShare * v_max * tau;
  problem.obstacle_rows.push_back(row);
  ++outcome.rows;
  outcome.pushed = true;
  if (!outcome.escaping) outcome.escape_direction = out;
  outcome.escaping = true;
}

}  // namespace

void KeepOutRule::Reset(const ObstacleMap& map) {
  largest_buffer_ = 0.0;
  for (int k = 0; k < map.size(); ++k) largest_buffer_ = std::max(largest_buffer_, map.obstacle(k).buffer);
}

double KeepOutRule::Quantile(int m) {
  if (m < 1) m = 1;
  while (static_cast<int>(quantiles_.size()) < m) {
    const double share = epsilon_ / static_cast<double>(quantiles_.size() + 1);
    quantiles_.push_back(boost::math::quantile(boost::math::complement(boost::math::normal(), share)));
  }
  return quantiles_[static_cast<std::size_t>(m - 1)];
}

// The unit normal pointing out of obstacle k at p's nearest boundary point: away from it outside
// the obstacle, towards it inside. At a point on the boundary itself, the signed distance's
// gradient says which way is out.
Vec2 KeepOutRule::OutwardNormal(const ObstacleMap& map, int obstacle, const Vec2& p, const Vec2& nearest) const {
  const double inside = map.SignedDistance(obstacle, p) < 0.0 ? -1.0 : 1.0;
  const Vec2 away = p - nearest;
  if (away.norm() > kSamePoint) return inside * away / away.norm();
  const double h = 1e-6;
  const Vec2 gradient(map.SignedDistance(obstacle, p + Vec2(h, 0)) - map.SignedDistance(obstacle, p - Vec2(h, 0)),
                      map.SignedDistance(obstacle, p + Vec2(0, h)) - map.SignedDistance(obstacle, p - Vec2(0, h)));
  return gradient.norm() > 0.0 ? Vec2(gradient / gradient.norm()) : Vec2::UnitX();
}

void KeepOutRule::AddRow(int index, int obstacle, const Vec2& normal, double offset, const KeepOutUav& uav,
                         double tau, StepProblem& problem, KeepOutOutcome& outcome) const {
  const double start = normal.dot(uav.position);
  const double reach = uav.v_max * tau;
  // Out of reach this step: the row cannot bind.
  if (start - reach >= offset) return;
  if (start < offset) {
    offset = std::min(offset, start + kEscapeShare * reach);
    outcome.pushed = true;
  }
  ObstacleRow row;
  row.uav = index;
  row.obstacle = obstacle;
  row.normal = normal;
  row.offset = offset;
  problem.obstacle_rows.push_back(row);
  ++outcome.rows;
}

KeepOutOutcome KeepOutRule::Apply(const ObstacleMap& map, int index, const KeepOutUav& uav, double tau, bool faces,
                                  StepProblem& problem) {
  KeepOutOutcome outcome;
  if (map.empty()) return outcome;
  const Vec2& p = uav.position;
  const double range = uav.v_max * tau + uav.radius + largest_buffer_ + std::max(kQuerySigmas, Quantile(16)) * uav.sigma;
  map.Near(p, range, nearby_);
  for (std::size_t first = 0; first < nearby_.size();) {
    const int k = nearby_[first].obstacle;
    std::size_t last = first;
    while (last < nearby_.size() && nearby_[last].obstacle == k) ++last;
    const Obstacle& obstacle = map.obstacle(k);
    // The obstacle's boundary point nearest the estimate.
    std::size_t nearest = first;
    for (std::size_t j = first; j < last; ++j)
      if (nearby_[j].distance < nearby_[nearest].distance) nearest = j;
    const double signed_distance = map.SignedDistance(k, p);
    if (signed_distance < obstacle.buffer) {
      // Inside the keep-out region: leave it by the shortest way.
      PushEscapeRow(problem, outcome, index, k, OutwardNormal(map, k, p, nearby_[nearest].nearest), p, uav.v_max, tau);
      first = last;
      continue;
    }
    const double margin = uav.radius + obstacle.buffer;
    if (map.Convex(k)) {
      const Vec2& q = nearby_[nearest].nearest;
      const Vec2 n = OutwardNormal(map, k, p, q);
      const int rows_before = outcome.rows;
      AddRow(index, k, n, n.dot(q) + margin + Quantile(1) * uav.sigma, uav, tau, problem, outcome);
      const Ring& ring = map.ConvexRing(k);
      if (faces && outcome.rows > rows_before && !ring.empty()) {
        // Any one face held at both ends keeps the step out: the face chosen is a function of
        // the estimate, so each face carries the whole eps.
        ObstacleRow& row = problem.obstacle_rows.back();
        row.first_face = static_cast<int>(problem.obstacle_faces.size());
        for (std::size_t v = 0; v < ring.size(); ++v) {
          const Vec2 edge = ring[(v + 1) % ring.size()] - ring[v];
          if (!(edge.norm() > 0.0)) continue;
          const Vec2 normal = Vec2(edge.y(), -edge.x()) / edge.norm();  // outward of an anticlockwise ring
          problem.obstacle_faces.push_back({normal, normal.dot(ring[v]) + margin + Quantile(1) * uav.sigma});
        }
        row.face_count = static_cast<int>(problem.obstacle_faces.size()) - row.first_face;
      }
    } else {
      HorizontalRows(map, index, k, first, last, uav, tau, problem, outcome);
    }
    first = last;
  }
  return outcome;
}

void KeepOutRule::HorizontalRows(const ObstacleMap& map, int index, int k, std::size_t first, std::size_t last,
                                 const KeepOutUav& uav, double tau, StepProblem& problem, KeepOutOutcome& outcome) {
  const Vec2& p = uav.position;
  const double margin = uav.radius + map.obstacle(k).buffer;
  if (map.Convex(k)) {
    std::size_t nearest = first;
    for (std::size_t j = first; j < last; ++j)
      if (nearby_[j].distance < nearby_[nearest].distance) nearest = j;
    const Vec2& q = nearby_[nearest].nearest;
    const Vec2 n = OutwardNormal(map, k, p, q);
    AddRow(index, k, n, n.dot(q) + margin + Quantile(1) * uav.sigma, uav, tau, problem, outcome);
    return;
  }
  distinct_.clear();
  for (std::size_t j = first; j < last; ++j) {
    const Vec2& q = nearby_[j].nearest;
    if (std::none_of(distinct_.begin(), distinct_.end(), [&](const Vec2& seen) { return (seen - q).norm() <= kSamePoint; }))
      distinct_.push_back(q);
  }
  const double z = Quantile(static_cast<int>(distinct_.size()));
  for (const Vec2& q : distinct_) {
    const Vec2 n = OutwardNormal(map, k, p, q);
    AddRow(index, k, n, n.dot(q) + margin + z * uav.sigma, uav, tau, problem, outcome);
  }
}

KeepOutOutcome KeepOutRule::Apply3(const ObstacleMap& map, int index, const KeepOut3Uav& uav, double tau,
                                   StepProblem& problem) {
  KeepOutOutcome outcome;
  if (map.empty()) return outcome;
  const KeepOutUav& plane = uav.plane;
  const Vec2& p = plane.position;
  const double range = plane.v_max * tau + plane.radius + largest_buffer_ + std::max(kQuerySigmas, Quantile(16)) * plane.sigma;
  map.Near(p, range, nearby_);
  const double reach_up = std::max(0.0, uav.climb_high) * tau, reach_down = std::max(0.0, -uav.climb_low) * tau;
  const auto vertical_row = [&](int k, double sign, double offset) {
    ObstacleRow row;
    row.uav = index;
    row.obstacle = k;
    row.normal = Vec2::Zero();
    row.normal_z = sign;
    row.offset = offset;
    problem.obstacle_rows.push_back(row);
    ++outcome.rows;
  };
  for (std::size_t first = 0; first < nearby_.size();) {
    const int k = nearby_[first].obstacle;
    std::size_t last = first;
    while (last < nearby_.size() && nearby_[last].obstacle == k) ++last;
    const Obstacle& obstacle = map.obstacle(k);
    const double body = plane.radius + obstacle.buffer;
    const double vertical = body + Quantile(1) * uav.sigma_vertical;
    const double low = PrismLow(obstacle), high = PrismHigh(obstacle);
    const double over = high + vertical, under = low - vertical;
    // Out of reach up or down this step: every climb rate keeps the vertical margin.
    if (uav.z - reach_down >= over || uav.z + reach_up <= under) {
      first = last;
      continue;
    }
    const bool room_over = over <= uav.band.max, room_under = under >= uav.band.min;
    const auto nearer_pass = [&]() {
      const double up = room_over ? over - uav.z : INFINITY, down = room_under ? uav.z - under : INFINITY;
      return up <= down ? over : under;
    };
    if (map.SignedDistance(k, p) < obstacle.buffer) {
      // Over or under its keep-out region: the vertical row, pushed out of the margin at
      // kEscapeShare of the climb rate when the start is inside it.
      if (uav.z >= high + body) {
        vertical_row(k, 1.0, std::min(over, uav.z + kEscapeShare * reach_up));
      } else if (uav.z <= low - body) {
        vertical_row(k, -1.0, -std::max(under, uav.z - kEscapeShare * reach_down));
      } else {
        // Inside the prism: out by the shorter of the horizontal way and a climb or descent the
        // band leaves room for.
        std::size_t nearest = first;
        for (std::size_t j = first; j < last; ++j)
          if (nearby_[j].distance < nearby_[nearest].distance) nearest = j;
        const double across = obstacle.buffer - map.SignedDistance(k, p);
        const double up = room_over ? high + body - uav.z : INFINITY, down = room_under ? uav.z - (low - body) : INFINITY;
        if (across <= std::min(up, down)) {
          PushEscapeRow(problem, outcome, index, k, OutwardNormal(map, k, p, nearby_[nearest].nearest), p, plane.v_max, tau);
        } else if (up <= down) {
          vertical_row(k, 1.0, uav.z + kEscapeShare * reach_up);
          if (std::isnan(outcome.climb_to)) outcome.climb_to = over;
        } else {
          vertical_row(k, -1.0, -(uav.z - kEscapeShare * reach_down));
          if (std::isnan(outcome.climb_to)) outcome.climb_to = under;
        }
      }
      first = last;
      continue;
    }
    // Beside it: its horizontal rows, or the vertical row its start already keeps, whichever asks
    // less of the straight step (each set is convex and holds at the start, so the step keeps it).
    horizontal_.obstacle_rows.clear();
    KeepOutOutcome beside;
    HorizontalRows(map, index, k, first, last, plane, tau, horizontal_, beside);
    double across_cost = beside.pushed ? INFINITY : 0.0;
    for (const ObstacleRow& row : horizontal_.obstacle_rows)
      across_cost += std::max(0.0, row.offset - row.normal.dot(uav.straight_end));
    const bool is_over = uav.z >= over, is_under = uav.z <= under;
    const double vertical_cost = is_over ? std::max(0.0, over - uav.straight_end_z) : std::max(0.0, uav.straight_end_z - under);
    if ((is_over || is_under) && !horizontal_.obstacle_rows.empty() && vertical_cost <= across_cost) {
      vertical_row(k, is_over ? 1.0 : -1.0, is_over ? over : -under);
    } else {
      for (const ObstacleRow& row : horizontal_.obstacle_rows) problem.obstacle_rows.push_back(row);
      outcome.rows += beside.rows;
      outcome.pushed = outcome.pushed || beside.pushed;
      // Across its way at this altitude, with room to pass: climb (or descend) to pass it.
      if (!is_over && !is_under && (room_over || room_under) && std::isnan(outcome.climb_to) &&
          map.SegmentClearance(k, p, uav.goal) < body + Quantile(1) * plane.sigma)
        outcome.climb_to = nearer_pass();
    }
    first = last;
  }
  return outcome;
}

}  // namespace ecaso::internal

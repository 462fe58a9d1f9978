#include "airspace/obstacle_map.h"

#include "airspace/geometry.h"

#include <boost/geometry/index/rtree.hpp>
#include <boost/iterator/function_output_iterator.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

namespace ecaso::internal {
namespace {

namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;
using geometry::Box;
using geometry::Point;
using Entry = std::pair<Box, int>;
using Tree = bgi::rtree<Entry, bgi::rstar<16>>;

constexpr double kInf = std::numeric_limits<double>::infinity();

Box BoxAround(const Vec2& lo, const Vec2& hi, double grow) {
  // The slack keeps a feature at exactly `grow` inside the box despite rounding of lo - grow.
  const double pad = grow + 1e-12 * (std::abs(grow) + std::abs(lo.x()) + std::abs(lo.y()) + std::abs(hi.x()) + std::abs(hi.y()));
  return {Point(lo.x() - pad, lo.y() - pad), Point(hi.x() + pad, hi.y() + pad)};
}

Box SegmentBox(const Vec2& a, const Vec2& b, double grow) { return BoxAround(a.cwiseMin(b), a.cwiseMax(b), grow); }

// The point of [a, b] nearest p.
Vec2 NearestOnSegment(const Vec2& a, const Vec2& b, const Vec2& p) {
  const Vec2 d = b - a;
  const double length2 = d.squaredNorm();
  if (!(length2 > 0.0)) return a;
  const double t = std::clamp((p - a).dot(d) / length2, 0.0, 1.0);
  return a + t * d;
}

double Cross(const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); }

// Distance between [a, b] and [c, d]: 0 when they meet, else the least of the four end-to-segment
// distances.
double SegmentsDistance(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = Cross(b - a, c - a), d2 = Cross(b - a, d - a);
  const double d3 = Cross(d - c, a - c), d4 = Cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return 0.0;
  return std::min({(NearestOnSegment(a, b, c) - c).norm(), (NearestOnSegment(a, b, d) - d).norm(),
                   (NearestOnSegment(c, d, a) - a).norm(), (NearestOnSegment(c, d, b) - b).norm()});
}

struct Feature {
  int obstacle = 0;
  int index = 0;  // within the obstacle
  bool circle = false;
  Vec2 a = Vec2::Zero(), b = Vec2::Zero();  // an edge's ends; a circle's centre in a
  double radius = 0.0;

  // The feature's point nearest p.
  Vec2 Nearest(const Vec2& p) const {
    if (!circle) return NearestOnSegment(a, b, p);
    const Vec2 d = p - a;
    const double n = d.norm();
    return n > 0.0 ? Vec2(a + d * (radius / n)) : Vec2(a + Vec2(radius, 0.0));
  }
};

}  // namespace

std::vector<Obstacle> RoutedPrisms(const std::vector<Obstacle>& obstacles, const AltitudeBand& band, double vertical_margin) {
  std::vector<Obstacle> routed;
  for (const Obstacle& o : obstacles) {
    const double margin = o.buffer + vertical_margin;
    const bool over = PrismHigh(o) + margin <= band.max;
    const bool under = PrismLow(o) - margin >= band.min;
    if (!over && !under) routed.push_back(o);
  }
  return routed;
}

struct ObstacleMap::Impl {
  std::vector<Obstacle> obstacles;
  std::vector<Feature> features;   // by obstacle, then feature: global id order is (obstacle, feature) order
  std::vector<Box> bounds;         // each obstacle's region box, buffer not included
  std::vector<double> edge_scale;  // a typical edge length per polygon: the first search radius
  std::vector<bool> convex;
  std::vector<Ring> convex_rings;
  double max_buffer = 0.0;
  Tree feature_tree;
  Tree obstacle_tree;

  // Distance from p to obstacle k's boundary, polygon only: boxes around p doubled until one holds
  // a feature of k no farther than its half-width, so every nearer feature is in it.
  double BoundaryDistance(int k, const Vec2& p) const {
    const Box& box = bounds[static_cast<std::size_t>(k)];
    const Vec2 lo(box.min_corner().get<0>(), box.min_corner().get<1>());
    const Vec2 hi(box.max_corner().get<0>(), box.max_corner().get<1>());
    const Vec2 outside = (lo - p).cwiseMax(p - hi).cwiseMax(Vec2::Zero());
    const double farthest = (p - lo).cwiseAbs().cwiseMax((p - hi).cwiseAbs()).norm();
    double r = std::max(outside.norm(), edge_scale[static_cast<std::size_t>(k)]);
    if (!(r > 0.0)) r = farthest;
    for (;;) {
      double best = kInf;
      const Box query = BoxAround(p, p, r);
      feature_tree.query(bgi::intersects(query), boost::make_function_output_iterator([&](const Entry& e) {
                           const Feature& f = features[static_cast<std::size_t>(e.second)];
                           if (f.obstacle == k) best = std::min(best, (f.Nearest(p) - p).norm());
                         }));
      if (best <= r || r >= farthest) return best;
      r = std::max(2.0 * r, std::isfinite(best) ? best : 0.0);
    }
  }

  // Whether p is inside polygon k's region (even-odd over all its rings): a ray towards +x,
  // its crossings found through the R-tree.
  bool InsidePolygon(int k, const Vec2& p) const {
    const Box& box = bounds[static_cast<std::size_t>(k)];
    if (p.x() < box.min_corner().get<0>() || p.x() > box.max_corner().get<0>() || p.y() < box.min_corner().get<1>() ||
        p.y() > box.max_corner().get<1>())
      return false;
    bool inside = false;
    const Box ray(Point(p.x(), p.y()), Point(box.max_corner().get<0>(), p.y()));
    feature_tree.query(bgi::intersects(ray), boost::make_function_output_iterator([&](const Entry& e) {
                         const Feature& f = features[static_cast<std::size_t>(e.second)];
                         if (f.obstacle != k || (f.a.y() > p.y()) == (f.b.y() > p.y())) return;
                         const double x = f.a.x() + (p.y() - f.a.y()) * (f.b.x() - f.a.x()) / (f.b.y() - f.a.y());
                         if (x > p.x()) inside = !inside;
                       }));
    return inside;
  }

  double Signed(int k, const Vec2& p) const {
    const Obstacle& o = obstacles[static_cast<std::size_t>(k)];
    if (!p.allFinite()) return std::numeric_limits<double>::quiet_NaN();  // the search would not end
    if (o.shape == ObstacleShape::kCircle) return (p - o.center).norm() - o.radius;
    const double d = BoundaryDistance(k, p);
    return InsidePolygon(k, p) ? -d : d;
  }
};

ObstacleMap::ObstacleMap() : impl_(std::make_unique<Impl>()) {}
ObstacleMap::~ObstacleMap() = default;
ObstacleMap::ObstacleMap(ObstacleMap&&) noexcept = default;
ObstacleMap& ObstacleMap::operator=(ObstacleMap&&) noexcept = default;

ObstacleMap::ObstacleMap(const std::vector<Obstacle>& obstacles) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.obstacles = obstacles;
  std::vector<Entry> feature_entries, obstacle_entries;
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    const Obstacle& o = obstacles[k];
    const int ki = static_cast<int>(k);
    m.max_buffer = std::max(m.max_buffer, o.buffer);
    Ring convex_ring;
    bool convex = true;
    if (o.shape == ObstacleShape::kCircle) {
      Feature f;
      f.obstacle = ki;
      f.circle = true;
      f.a = o.center;
      f.radius = o.radius;
      feature_entries.emplace_back(BoxAround(o.center, o.center, o.radius), static_cast<int>(m.features.size()));
      m.features.push_back(f);
      m.bounds.push_back(BoxAround(o.center, o.center, o.radius));
      m.edge_scale.push_back(o.radius);
    } else {
      int index = 0;
      Vec2 lo = Vec2::Constant(kInf), hi = Vec2::Constant(-kInf);
      double perimeter = 0.0;
      const auto add_ring = [&](const Ring& ring) {
        for (std::size_t i = 0; i < ring.size(); ++i) {
          Feature f;
          f.obstacle = ki;
          f.index = index++;
          f.a = ring[i];
          f.b = ring[(i + 1) % ring.size()];
          perimeter += (f.b - f.a).norm();
          lo = lo.cwiseMin(f.a);
          hi = hi.cwiseMax(f.a);
          feature_entries.emplace_back(SegmentBox(f.a, f.b, 0.0), static_cast<int>(m.features.size()));
          m.features.push_back(f);
        }
      };
      add_ring(o.outer);
      for (const Ring& hole : o.holes) add_ring(hole);
      m.bounds.push_back(BoxAround(lo, hi, 0.0));
      m.edge_scale.push_back(index > 0 ? perimeter / index : 0.0);

      // Convex: no holes and every turn the same way (collinear and repeated vertices aside).
      convex = o.holes.empty();
      const std::size_t n = o.outer.size();
      double area2 = 0.0;
      int sign = 0;
      for (std::size_t i = 0; i < n && convex; ++i) {
        const Vec2& prev = o.outer[(i + n - 1) % n];
        const Vec2& cur = o.outer[i];
        const Vec2& next = o.outer[(i + 1) % n];
        area2 += cur.x() * next.y() - next.x() * cur.y();
        const Vec2 u = cur - prev, v = next - cur;
        const double turn = u.x() * v.y() - u.y() * v.x();
        if (turn == 0.0) continue;
        const int s = turn > 0.0 ? 1 : -1;
        if (sign != 0 && s != sign) convex = false;
        sign = s;
      }
      if (convex) {
        // Anticlockwise, without the vertices that make no turn (their faces would be degenerate).
        for (std::size_t i = 0; i < n; ++i) {
          const Vec2& prev = o.outer[(i + n - 1) % n];
          const Vec2& cur = o.outer[i];
          const Vec2& next = o.outer[(i + 1) % n];
          const Vec2 u = cur - prev, v = next - cur;
          if (u.x() * v.y() - u.y() * v.x() != 0.0) convex_ring.push_back(cur);
        }
        if (area2 < 0.0) std::reverse(convex_ring.begin(), convex_ring.end());
      }
    }
    m.convex.push_back(convex);
    m.convex_rings.push_back(o.shape == ObstacleShape::kPolygon ? std::move(convex_ring) : Ring{});
    obstacle_entries.emplace_back(m.bounds.back(), ki);
  }
  // The packing constructors: O(n log n) and better trees than inserting one by one.
  m.feature_tree = Tree(feature_entries.begin(), feature_entries.end());
  m.obstacle_tree = Tree(obstacle_entries.begin(), obstacle_entries.end());
}

int ObstacleMap::size() const { return static_cast<int>(impl_->obstacles.size()); }

const Obstacle& ObstacleMap::obstacle(int k) const { return impl_->obstacles[static_cast<std::size_t>(k)]; }

void ObstacleMap::Near(const Vec2& p, double range, std::vector<Nearby>& out) const {
  out.clear();
  if (!(range >= 0.0)) return;
  const Impl& m = *impl_;
  m.feature_tree.query(bgi::intersects(BoxAround(p, p, range)), boost::make_function_output_iterator([&](const Entry& e) {
                         const Feature& f = m.features[static_cast<std::size_t>(e.second)];
                         const Vec2 nearest = f.Nearest(p);
                         const double distance = (nearest - p).norm();
                         if (distance <= range) out.push_back({f.obstacle, f.index, nearest, distance});
                       }));
  std::sort(out.begin(), out.end(),
            [](const Nearby& x, const Nearby& y) { return std::tie(x.obstacle, x.feature) < std::tie(y.obstacle, y.feature); });
}

double ObstacleMap::SignedDistance(int k, const Vec2& p) const { return impl_->Signed(k, p); }

double ObstacleMap::SegmentClearance(int k, const Vec2& a, const Vec2& b) const {
  const Impl& m = *impl_;
  const Obstacle& o = m.obstacles[static_cast<std::size_t>(k)];
  if (o.shape == ObstacleShape::kCircle) return (NearestOnSegment(a, b, o.center) - o.center).norm() - o.radius;
  const double fa = m.Signed(k, a), fb = m.Signed(k, b);
  // The segment's distance to the boundary: every edge nearer than the ends' lies in this box.
  const double reach = std::min(std::abs(fa), std::abs(fb));
  double to_boundary = reach;
  m.feature_tree.query(bgi::intersects(SegmentBox(a, b, reach)), boost::make_function_output_iterator([&](const Entry& e) {
                         const Feature& f = m.features[static_cast<std::size_t>(e.second)];
                         if (f.obstacle == k) to_boundary = std::min(to_boundary, SegmentsDistance(a, b, f.a, f.b));
                       }));
  // Clear of the boundary: the whole segment is on the side of its ends.
  if (to_boundary > 0.0 && fa > 0.0) return to_boundary;

  // The segment meets the region: the least signed distance along it, by branch and bound on the
  // signed distance, which is 1-Lipschitz (so |b - a| in t): an interval whose bound cannot beat
  // the best value by tol is dropped.
  const double length = (b - a).norm();
  const double tol = 1e-9 * (1.0 + length);
  double best = std::min({fa, fb, to_boundary > 0.0 ? kInf : 0.0});
  int budget = 4000;
  const auto search = [&](auto&& self, double t0, double f0, double t1, double f1, int depth) -> void {
    if (0.5 * (f0 + f1) - 0.5 * length * (t1 - t0) >= best - tol || depth > 60 || budget <= 0) return;
    --budget;
    const double tm = 0.5 * (t0 + t1);
    const double fm = m.Signed(k, a + tm * (b - a));
    best = std::min(best, fm);
    // The lower half first when its bound is lower: the better value prunes more of the other.
    if (f0 <= f1) {
      self(self, t0, f0, tm, fm, depth + 1);
      self(self, tm, fm, t1, f1, depth + 1);
    } else {
      self(self, tm, fm, t1, f1, depth + 1);
      self(self, t0, f0, tm, fm, depth + 1);
    }
  };
  search(search, 0.0, fa, 1.0, fb, 0);
  return best;
}

double ObstacleMap::PrismClearance(int k, const Vec2& a, double za, const Vec2& b, double zb, double low, double high,
                                   double grow) const {
  if (!std::isfinite(low) && !std::isfinite(high)) return SegmentClearance(k, a, b) - grow;
  const Impl& m = *impl_;
  const double dz = zb - za;
  const auto v = [&](double t) {
    const double z = za + t * dz;
    return std::max(low - grow - z, z - high - grow);
  };
  const auto f = [&](double t) { return std::max(m.Signed(k, a + t * (b - a)) - grow, v(t)); };
  // The least of max(h, v) is at most c exactly when some t has both h(t) <= c and v(t) <= c.
  // v is convex (the larger of two linear functions), so {v <= c} is one interval of t, and the
  // least h over it is the 2D clearance of that piece of the chord: bisect on c.
  const auto at_most = [&](double c) {
    const double z_low = low - grow - c, z_high = high + grow + c;
    if (!(z_low <= z_high)) return false;
    double t0 = 0.0, t1 = 1.0;
    if (dz == 0.0) {
      if (za < z_low || za > z_high) return false;
    } else {
      const double ta = (z_low - za) / dz, tb = (z_high - za) / dz;
      t0 = std::max(0.0, std::min(ta, tb));
      t1 = std::min(1.0, std::max(ta, tb));
      if (!(t0 <= t1)) return false;
    }
    return SegmentClearance(k, a + t0 * (b - a), a + t1 * (b - a)) - grow <= c;
  };
  double least_v = std::min(v(0.0), v(1.0));
  if (std::isfinite(low) && std::isfinite(high) && dz != 0.0)
    least_v = std::min(least_v, v(std::clamp((0.5 * (low + high) - za) / dz, 0.0, 1.0)));
  double lo = std::max(SegmentClearance(k, a, b) - grow, least_v);
  double hi = std::min(f(0.0), f(1.0));
  const double tol = 1e-9 * (1.0 + std::max((b - a).norm(), std::abs(dz)));
  for (int i = 0; i < 200 && hi - lo > tol; ++i) {
    const double mid = 0.5 * (lo + hi);
    (at_most(mid) ? hi : lo) = mid;
  }
  return hi;
}

void ObstacleMap::Candidates(const Vec2& a, const Vec2& b, double grow, std::vector<int>& out) const {
  out.clear();
  const Impl& m = *impl_;
  if (m.obstacles.empty()) return;
  const Vec2 lo = a.cwiseMin(b), hi = a.cwiseMax(b);
  m.obstacle_tree.query(bgi::intersects(BoxAround(lo, hi, grow + m.max_buffer)),
                        boost::make_function_output_iterator([&](const Entry& e) {
                          const double g = grow + m.obstacles[static_cast<std::size_t>(e.second)].buffer;
                          if (bg::intersects(BoxAround(lo, hi, g), e.first)) out.push_back(e.second);
                        }));
  std::sort(out.begin(), out.end());
}

bool ObstacleMap::Convex(int k) const { return impl_->convex[static_cast<std::size_t>(k)]; }

const Ring& ObstacleMap::ConvexRing(int k) const { return impl_->convex_rings[static_cast<std::size_t>(k)]; }

}  // namespace ecaso::internal

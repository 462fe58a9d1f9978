#include "airspace/route_map.h"

#include "airspace/geometry.h"

// g++ reports Boost.Geometry's multi-polygon envelope state as maybe uninitialized at -O2 and
// above, inside boost/geometry/algorithms/detail/expand/indexed.hpp: a false positive.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include <boost/geometry.hpp>
#include <boost/geometry/index/rtree.hpp>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/dijkstra_shortest_paths.hpp>
#include <boost/property_map/function_property_map.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <utility>

namespace ecaso::internal {
namespace {

namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;
using geometry::Box;
using geometry::MultiPolygon;
using geometry::Point;
using geometry::Polygon;
using geometry::Segment;
using EdgeValue = std::pair<Segment, int>;  // an edge and its obstacle
using BoxValue = std::pair<Box, int>;
using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS, boost::no_property,
                                    boost::property<boost::edge_weight_t, double>>;

// A circle is grown as this circumscribed polygon: its routes are at most 1/cos(pi/16) - 1 = 2 %
// longer than around the true circle.
constexpr int kCircleSides = 16;
// Angular buckets of the horizon that culls hidden nodes before the exact segment test.
constexpr int kBuckets = 720;

Point P(const Vec2& v) { return {v.x(), v.y()}; }
Vec2 V(const Point& p) { return {bg::get<0>(p), bg::get<1>(p)}; }
double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// The shape's bounding box (outer rings hold every point).
Box BoxOf(const MultiPolygon& shape) {
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Polygon& poly : shape)
    for (const Point& p : poly.outer()) {
      lo = lo.cwiseMin(V(p));
      hi = hi.cwiseMax(V(p));
    }
  return {P(lo), P(hi)};
}

Polygon::ring_type ClosedRing(const Ring& ring) {
  Polygon::ring_type out;
  for (const Vec2& v : ring) out.push_back(P(v));
  out.push_back(out.front());
  return out;
}

// The obstacle (its buffer included) grown by `grow` m: miter joins, so the polygon contains the
// exactly grown region; a circle as its circumscribed polygon. `grow` may be slightly negative.
MultiPolygon Grown(const Obstacle& o, double grow) {
  MultiPolygon out;
  const double g = o.buffer + grow;
  if (o.shape == ObstacleShape::kCircle) {
    const double r = o.radius + g;
    if (!(r > 0.0)) return out;
    const double vertex = r / std::cos(std::numbers::pi / kCircleSides);
    Polygon poly;
    for (int k = 0; k < kCircleSides; ++k) {
      const double a = -2.0 * std::numbers::pi * (k + 0.5) / kCircleSides;  // clockwise
      poly.outer().push_back(P(o.center + vertex * Vec2(std::cos(a), std::sin(a))));
    }
    poly.outer().push_back(poly.outer().front());
    out.push_back(std::move(poly));
    return out;
  }
  Polygon poly;
  poly.outer() = ClosedRing(o.outer);
  for (const Ring& hole : o.holes) poly.inners().push_back(ClosedRing(hole));
  bg::correct(poly);
  if (g == 0.0) {
    out.push_back(std::move(poly));
    return out;
  }
  bg::buffer(poly, out, bg::strategy::buffer::distance_symmetric<double>(g), bg::strategy::buffer::side_straight(),
             bg::strategy::buffer::join_miter(3.0), bg::strategy::buffer::end_flat(),
             bg::strategy::buffer::point_square());
  if (out.empty() && g < 0.0) out.push_back(std::move(poly));  // a shrink that erased it: keep it
  return out;
}

// The node shapes: rings of the union of the grown obstacles, each a cyclic list of vertices.
struct NodeRing {
  std::vector<Vec2> points;
  bool material_left = false;  // whether the obstacle lies left of the traversal
};

// The union of overlapping shapes, cluster by cluster (clusters found through their boxes).
MultiPolygon UnionOf(std::vector<MultiPolygon> shapes) {
  const std::size_t n = shapes.size();
  std::vector<BoxValue> boxes;
  for (std::size_t i = 0; i < n; ++i)
    if (!shapes[i].empty()) boxes.emplace_back(BoxOf(shapes[i]), static_cast<int>(i));
  const bgi::rtree<BoxValue, bgi::rstar<16>> tree(boxes.begin(), boxes.end());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int i) {
    while (parent[static_cast<std::size_t>(i)] != i) i = parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    return i;
  };
  for (const BoxValue& b : boxes)
    for (auto it = tree.qbegin(bgi::intersects(b.first)); it != tree.qend(); ++it) {
      const int x = find(b.second), y = find(it->second);
      if (x != y && bg::intersects(shapes[static_cast<std::size_t>(b.second)], shapes[static_cast<std::size_t>(it->second)]))
        parent[static_cast<std::size_t>(std::max(x, y))] = std::min(x, y);
    }
  std::vector<std::vector<int>> clusters(n);
  for (const BoxValue& b : boxes) clusters[static_cast<std::size_t>(find(b.second))].push_back(b.second);
  MultiPolygon all;
  for (std::vector<int>& members : clusters) {
    if (members.empty()) continue;
    std::sort(members.begin(), members.end());
    std::vector<MultiPolygon> parts;
    for (int m : members) parts.push_back(std::move(shapes[static_cast<std::size_t>(m)]));
    while (parts.size() > 1) {  // pairwise, so that each union stays small
      std::vector<MultiPolygon> next;
      for (std::size_t i = 0; i + 1 < parts.size(); i += 2) {
        MultiPolygon joined;
        try {
          bg::union_(parts[i], parts[i + 1], joined);
        } catch (const bg::exception&) {
          // Overlay refused the pair (rounding): both kept, their nodes inside each other dropped later.
          joined = parts[i];
          joined.insert(joined.end(), parts[i + 1].begin(), parts[i + 1].end());
        }
        next.push_back(std::move(joined));
      }
      if (parts.size() % 2 == 1) next.push_back(std::move(parts.back()));
      parts = std::move(next);
    }
    for (Polygon& poly : parts.front()) all.push_back(std::move(poly));
  }
  return all;
}

}  // namespace

struct RouteMap::Impl {
  double clearance = 0.0;
  double tol = 0.0;  // lengths below it are rounding
  // Test shapes: each obstacle grown by slightly less than the clearance, so that a segment that
  // runs along a node shape's edge or ends at its vertex stays clear of them.
  std::vector<MultiPolygon> tests;
  bgi::rtree<EdgeValue, bgi::rstar<16>> test_edges;
  bgi::rtree<BoxValue, bgi::rstar<16>> test_boxes;
  // Node shapes: the union of the obstacles grown by the clearance.
  std::vector<NodeRing> rings;
  std::vector<std::pair<Vec2, Vec2>> edges;  // every ring's edges
  std::vector<Vec2> vertices;                // every ring's vertices, ring by ring
  bgi::rtree<EdgeValue, bgi::rstar<16>> node_edges;
  // The graph's nodes: convex vertices of the node shapes, with their ring neighbours.
  struct Node {
    Vec2 at, prev, next;
    int vertex = 0;  // index into `vertices`
  };
  std::vector<Node> nodes;
  Graph graph;

  bool InsideTest(const Vec2& p) const {
    for (auto it = test_boxes.qbegin(bgi::intersects(P(p))); it != test_boxes.qend(); ++it)
      if (bg::within(P(p), tests[static_cast<std::size_t>(it->second)])) return true;
    return false;
  }

  // Whether [a, b] crosses no test shape's edge (its ends are taken as outside every test shape).
  bool SegmentClear(const Vec2& a, const Vec2& b) const {
    const Segment s(P(a), P(b));
    for (auto it = test_edges.qbegin(bgi::intersects(s)); it != test_edges.qend(); ++it) return false;
    return true;
  }

  // Whether the line from the node through `w` only touches the node's shape (both ring
  // neighbours on one side): only such edges can lie on a shortest path.
  static bool Tangent(const Node& n, const Vec2& w) {
    const Vec2 d = w - n.at;
    const auto side = [&](const Vec2& v) {  // -1, 0 (within rounding of the line), 1
      const double c = Cross(d, v - n.at);
      return std::abs(c) <= 1e-9 * d.norm() * (v - n.at).norm() ? 0 : c > 0.0 ? 1 : -1;
    };
    return side(n.prev) * side(n.next) >= 0;
  }

  // A horizon seen from p: per angular bucket, the distance beyond which every point is hidden
  // behind a node-shape edge that the sight line crosses inside it.
  struct Horizon {
    std::vector<double> reach = std::vector<double>(kBuckets);
    std::vector<double> angle, distance;  // of each vertex from p
  };
  static int BucketOf(double angle) {
    const double w = 2.0 * std::numbers::pi / kBuckets;
    int k = static_cast<int>(std::floor((angle + std::numbers::pi) / w));
    return ((k % kBuckets) + kBuckets) % kBuckets;
  }
  void See(const Vec2& p, Horizon& h) const {
    std::fill(h.reach.begin(), h.reach.end(), std::numeric_limits<double>::infinity());
    h.angle.resize(vertices.size());
    h.distance.resize(vertices.size());
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      const Vec2 d = vertices[i] - p;
      h.angle[i] = std::atan2(d.y(), d.x());
      h.distance[i] = d.norm();
    }
    const double w = 2.0 * std::numbers::pi / kBuckets;
    std::size_t base = 0;
    for (const NodeRing& ring : rings) {
      const std::size_t m = ring.points.size();
      for (std::size_t i = 0; i < m; ++i) {
        const std::size_t ia = base + i, ib = base + (i + 1) % m;
        const Vec2 &a = vertices[ia], &b = vertices[ib];
        if (h.distance[ia] <= tol || h.distance[ib] <= tol) continue;
        const Vec2 ab = b - a;
        if (std::abs(Cross(ab, p - a)) <= tol * ab.norm()) continue;  // p on the edge's line
        double turn = h.angle[ib] - h.angle[ia];
        if (turn > std::numbers::pi) turn -= 2.0 * std::numbers::pi;
        if (turn < -std::numbers::pi) turn += 2.0 * std::numbers::pi;
        const double lo = std::min(h.angle[ia], h.angle[ia] + turn) + std::numbers::pi;
        const double hi = std::max(h.angle[ia], h.angle[ia] + turn) + std::numbers::pi;
        const long first = static_cast<long>(std::floor(lo / w)) + 1, last = static_cast<long>(std::ceil(hi / w)) - 2;
        const double r = std::max(h.distance[ia], h.distance[ib]);
        for (long k = first; k <= last; ++k) {
          double& reach = h.reach[static_cast<std::size_t>(((k % kBuckets) + kBuckets) % kBuckets)];
          reach = std::min(reach, r);
        }
      }
      base += m;
    }
  }
  bool Hidden(const Horizon& h, const Node& n) const {
    const auto v = static_cast<std::size_t>(n.vertex);
    return h.distance[v] > h.reach[static_cast<std::size_t>(BucketOf(h.angle[v]))] * (1.0 + 1e-9) + tol;
  }

  // The nodes that p sees along a tangent, ascending, with their distances.
  void Visible(const Vec2& p, Horizon& h, std::vector<std::pair<int, double>>& out) const {
    out.clear();
    See(p, h);
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const Node& n = nodes[i];
      if (!Tangent(n, p) || Hidden(h, n)) continue;
      if (SegmentClear(p, n.at)) out.emplace_back(static_cast<int>(i), (n.at - p).norm());
    }
  }

  // The nearest point outside the node shapes (on their boundary), for a point inside them.
  Vec2 Exit(const Vec2& p) const {
    for (auto it = node_edges.qbegin(bgi::nearest(P(p), static_cast<unsigned>(node_edges.size()))); it != node_edges.qend(); ++it) {
      const Vec2 a = V(it->first.first), b = V(it->first.second);
      const Vec2 ab = b - a;
      const double t = ab.squaredNorm() > 0.0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
      const Vec2 q = a + t * ab;
      if (!InsideTest(q)) return q;
    }
    return p;
  }

  void Build(const std::vector<Obstacle>& obstacles);
};

void RouteMap::Impl::Build(const std::vector<Obstacle>& obstacles) {
  double scale = 1.0, grow_max = clearance;
  for (const Obstacle& o : obstacles) {
    grow_max = std::max(grow_max, o.buffer + clearance);
    if (o.shape == ObstacleShape::kCircle) scale = std::max({scale, std::abs(o.center.x()) + o.radius, std::abs(o.center.y()) + o.radius});
    for (const Vec2& v : o.outer) scale = std::max({scale, std::abs(v.x()), std::abs(v.y())});
  }
  tol = 1e-9 * (scale + grow_max);
  // The test shapes sit `shrink` inside the node shapes: far above rounding, far below any length that matters.
  const double shrink = 1e-7 * (scale + grow_max) + 1e-6 * grow_max;

  std::vector<MultiPolygon> grown;
  std::vector<EdgeValue> test_edge_values;
  std::vector<BoxValue> box_values;
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    grown.push_back(Grown(obstacles[k], clearance));
    tests.push_back(Grown(obstacles[k], clearance - shrink));
    const auto id = static_cast<int>(k);
    if (tests.back().empty()) continue;
    box_values.emplace_back(BoxOf(tests.back()), id);
    for (const Polygon& poly : tests.back()) {
      const auto add = [&](const Polygon::ring_type& r) {
        for (std::size_t i = 0; i + 1 < r.size(); ++i) test_edge_values.emplace_back(Segment(r[i], r[i + 1]), id);
      };
      add(poly.outer());
      for (const auto& inner : poly.inners()) add(inner);
    }
  }
  test_edges = decltype(test_edges)(test_edge_values.begin(), test_edge_values.end());
  test_boxes = decltype(test_boxes)(box_values.begin(), box_values.end());

  const MultiPolygon merged = UnionOf(std::move(grown));
  std::vector<EdgeValue> node_edge_values;
  const auto add_ring = [&](const Polygon::ring_type& r, bool outer) {
    NodeRing ring;
    for (std::size_t i = 0; i + 1 < r.size(); ++i) {
      const Vec2 v = V(r[i]);
      if (ring.points.empty() || (v - ring.points.back()).norm() > tol) ring.points.push_back(v);
    }
    while (ring.points.size() > 1 && (ring.points.front() - ring.points.back()).norm() <= tol) ring.points.pop_back();
    // Buffer and union leave vertices on straight edges: without them each vertex's neighbours
    // give its true corner.
    for (bool removed = true; removed && ring.points.size() >= 3;) {
      removed = false;
      for (std::size_t i = 0; i < ring.points.size() && ring.points.size() >= 3; ++i) {
        const std::size_t n = ring.points.size();
        const Vec2 &prev = ring.points[(i + n - 1) % n], &at = ring.points[i], &next = ring.points[(i + 1) % n];
        if (std::abs(Cross(at - prev, next - at)) <= 1e-12 * (at - prev).norm() * (next - at).norm() &&
            (at - prev).dot(next - at) > 0.0) {
          ring.points.erase(ring.points.begin() + static_cast<std::ptrdiff_t>(i));
          removed = true;
        }
      }
    }
    if (ring.points.size() < 3) return;
    double area = 0.0;
    for (std::size_t i = 0; i < ring.points.size(); ++i) area += Cross(ring.points[i], ring.points[(i + 1) % ring.points.size()]);
    ring.material_left = (area > 0.0) == outer;
    rings.push_back(std::move(ring));
  };
  for (const Polygon& poly : merged) {
    add_ring(poly.outer(), true);
    for (const auto& inner : poly.inners()) add_ring(inner, false);
  }
  for (const NodeRing& ring : rings) {
    const std::size_t m = ring.points.size();
    for (std::size_t i = 0; i < m; ++i) {
      const Vec2 &prev = ring.points[(i + m - 1) % m], &at = ring.points[i], &next = ring.points[(i + 1) % m];
      edges.emplace_back(at, next);
      node_edge_values.emplace_back(Segment(P(at), P(next)), 0);
      const double turn = Cross(at - prev, next - at);
      const bool convex = ring.material_left ? turn > tol * (at - prev).norm() : turn < -tol * (at - prev).norm();
      if (convex && !InsideTest(at)) nodes.push_back({at, prev, next, static_cast<int>(vertices.size())});
      vertices.push_back(at);
    }
  }
  node_edges = decltype(node_edges)(node_edge_values.begin(), node_edge_values.end());

  graph = Graph(nodes.size());
  Horizon h;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    See(nodes[i].at, h);
    for (std::size_t j = i + 1; j < nodes.size(); ++j) {
      const Node &u = nodes[i], &w = nodes[j];
      if (!Tangent(u, w.at) || !Tangent(w, u.at) || Hidden(h, w)) continue;
      if (SegmentClear(u.at, w.at)) boost::add_edge(i, j, (w.at - u.at).norm(), graph);
    }
  }
}

RouteMap::RouteMap(const std::vector<Obstacle>& obstacles, double clearance) : impl_(std::make_unique<Impl>()) {
  impl_->clearance = clearance;
  impl_->Build(obstacles);
}
RouteMap::~RouteMap() = default;
RouteMap::RouteMap(RouteMap&&) noexcept = default;
RouteMap& RouteMap::operator=(RouteMap&&) noexcept = default;

double RouteMap::clearance() const { return impl_->clearance; }

int RouteMap::NearestObstacle(const Vec2& p) const {
  const auto it = impl_->test_edges.qbegin(bgi::nearest(P(p), 1));
  return it == impl_->test_edges.qend() ? -1 : it->second;
}

bool RouteMap::Clear(const Vec2& a, const Vec2& b) const {
  return !impl_->InsideTest(a) && !impl_->InsideTest(b) && impl_->SegmentClear(a, b);
}

namespace {
struct Found {
  std::size_t node;
};
struct StopAtTarget : boost::default_dijkstra_visitor {
  const std::vector<char>* ends = nullptr;
  void examine_vertex(std::size_t u, const Graph&) const {
    if ((*ends)[u]) throw Found{u};
  }
};
}  // namespace

int RouteMap::corner_count() const { return static_cast<int>(impl_->nodes.size()); }
Vec2 RouteMap::corner(int index) const { return impl_->nodes[static_cast<std::size_t>(index)].at; }

std::optional<std::vector<Vec2>> RouteMap::Route(const Vec2& from, const Vec2& to) const {
  return Route(from, to, CornerCost{}, nullptr);
}

std::optional<std::vector<Vec2>> RouteMap::Route(const Vec2& from, const Vec2& to, const CornerCost& corner_cost,
                                                 std::vector<int>* corners) const {
  const Impl& m = *impl_;
  if (corners) corners->clear();
  const auto cost = [&](long u, std::size_t v) { return corner_cost ? corner_cost(static_cast<int>(u), static_cast<int>(v)) : 0.0; };
  std::vector<Vec2> head{from}, tail{to};
  Vec2 a = from, b = to;
  if (m.InsideTest(a)) head.push_back(a = m.Exit(a));
  if (m.InsideTest(b)) tail.push_back(b = m.Exit(b));
  const auto join = [&](std::vector<Vec2> middle) {
    std::vector<Vec2> out = head;
    for (const Vec2& v : middle) out.push_back(v);
    for (auto it = tail.rbegin(); it != tail.rend(); ++it)
      if ((*it - out.back()).norm() > m.tol || it + 1 == tail.rend()) out.push_back(*it);
    return out;
  };
  if ((a - b).norm() <= m.tol || m.SegmentClear(a, b)) return join({});

  Impl::Horizon h;
  std::vector<std::pair<int, double>> sources, ends;
  m.Visible(a, h, sources);
  m.Visible(b, h, ends);
  if (sources.empty() || ends.empty()) return std::nullopt;

  // Dijkstra from every node `a` sees, with the potential |v - b| (A*'s heuristic) folded into
  // the weights: the first node examined that sees b ends the shortest route.
  const std::size_t n = m.nodes.size();
  std::vector<double> potential(n), distance(n, std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < n; ++i) potential[i] = (m.nodes[i].at - b).norm();
  std::vector<std::size_t> pred(n);
  std::iota(pred.begin(), pred.end(), std::size_t{0});
  std::vector<char> is_end(n, 0);
  for (const auto& [v, d] : ends) is_end[static_cast<std::size_t>(v)] = 1;
  std::vector<std::size_t> starts;
  for (const auto& [v, d] : sources) {
    distance[static_cast<std::size_t>(v)] = d + potential[static_cast<std::size_t>(v)] + cost(-1, static_cast<std::size_t>(v));
    starts.push_back(static_cast<std::size_t>(v));
  }
  const auto length = boost::get(boost::edge_weight, m.graph);
  const auto weight = boost::make_function_property_map<Graph::edge_descriptor, double>([&](const Graph::edge_descriptor& e) {
    return std::max(0.0, boost::get(length, e) - potential[boost::source(e, m.graph)] + potential[boost::target(e, m.graph)]) +
           cost(static_cast<long>(boost::source(e, m.graph)), boost::target(e, m.graph));
  });
  StopAtTarget visitor;
  visitor.ends = &is_end;
  std::optional<std::size_t> last;
  try {
    boost::dijkstra_shortest_paths_no_init(m.graph, starts.begin(), starts.end(), pred.data(), distance.data(), weight,
                                           boost::get(boost::vertex_index, m.graph), std::less<double>(),
                                           std::plus<double>(), 0.0, visitor);
  } catch (const Found& found) {
    last = found.node;
  }
  if (!last) return std::nullopt;
  std::vector<Vec2> middle;
  for (std::size_t v = *last;; v = pred[v]) {
    middle.push_back(m.nodes[v].at);
    if (corners) corners->push_back(static_cast<int>(v));
    if (pred[v] == v) break;
  }
  std::reverse(middle.begin(), middle.end());
  if (corners) std::reverse(corners->begin(), corners->end());
  return join(std::move(middle));
}

}  // namespace ecaso::internal

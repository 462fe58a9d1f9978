#include "ecaso/validation.h"

#include "airspace/geometry.h"
#include "airspace/obstacle_map.h"

#include <boost/geometry/algorithms/correct.hpp>
// GCC 12 sees a false maybe-uninitialized in is_valid's rescale policy once it is inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/geometry/algorithms/is_valid.hpp>
#pragma GCC diagnostic pop
#include "airspace/route_map.h"

#include <boost/geometry/geometries/box.hpp>
#include <boost/geometry/geometries/point.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#include <boost/geometry/index/rtree.hpp>
#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

namespace ecaso {
namespace {

std::string Format(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// An id as messages quote it: at most 60 bytes of it.
std::string QuotedId(const std::string& id) {
  if (id.size() <= 60) return "\"" + id + "\"";
  std::size_t cut = 60;
  while (cut > 0 && (static_cast<unsigned char>(id[cut]) & 0xC0) == 0x80) --cut;
  return "\"" + id.substr(0, cut) + "...\"";
}

// The kind an error counts under: its path without array indices, "uavs[3].start[0]" -> "uavs[].start[]".
std::string KindOf(const std::string& path) {
  std::string kind;
  kind.reserve(path.size());
  for (std::size_t i = 0; i < path.size(); ++i) {
    kind += path[i];
    if (path[i] == '[')
      while (i + 1 < path.size() && path[i + 1] >= '0' && path[i + 1] <= '9') ++i;
  }
  return kind;
}

class Checker {
 public:
  explicit Checker(CappedErrors& errors, const std::function<bool(const std::string&)>* skip = nullptr)
      : errors_(errors), skip_(skip) {}

  void Fail(const std::string& path, const std::string& what) {
    if (skip_ == nullptr || !*skip_ || !(*skip_)(path)) errors_.Add({path, path + " " + what});
  }

  // Returns false (and records why) unless value is finite.
  bool Finite(const std::string& path, double value) {
    if (std::isfinite(value)) return true;
    Fail(path, "must be a finite number (got " + Format(value) + ")");
    return false;
  }
  void Positive(const std::string& path, double value) {
    if (Finite(path, value) && !(value > 0.0)) Fail(path, "must be > 0 (got " + Format(value) + ")");
  }
  void NonNegative(const std::string& path, double value) {
    if (Finite(path, value) && value < 0.0) Fail(path, "must be >= 0 (got " + Format(value) + ")");
  }
  void IntRange(const std::string& path, long long value, long long low, long long high) {
    if (value < low || value > high)
      Fail(path, "must be between " + std::to_string(low) + " and " + std::to_string(high) + " (got " +
                     std::to_string(value) + ")");
  }
  bool FinitePoint(const std::string& path, const Vec2& p) {
    return Coordinate(path + "[0]", p.x()) & Coordinate(path + "[1]", p.y());
  }
  bool Coordinate(const std::string& path, double value) {
    if (!Finite(path, value)) return false;
    if (std::abs(value) <= kMaxCoordinate) return true;
    Fail(path, "must be within +-" + Format(kMaxCoordinate) + " m (got " + Format(value) + ")");
    return false;
  }
  // A positive value at most `high` (and at least `low` where given), with its unit in messages.
  bool PositiveAtMost(const std::string& path, double value, double low, double high, const char* unit) {
    if (!Finite(path, value)) return false;
    if (!(value > 0.0)) return Fail(path, "must be > 0 (got " + Format(value) + ")"), false;
    if (value < low) return Fail(path, "must be at least " + Format(low) + " " + unit + " (got " + Format(value) + ")"), false;
    if (value > high) return Fail(path, "must be at most " + Format(high) + " " + unit + " (got " + Format(value) + ")"), false;
    return true;
  }
  void AtMost(const std::string& path, double value, double high, const char* unit) {
    if (std::isfinite(value) && value > high)
      Fail(path, "must be at most " + Format(high) + " " + unit + " (got " + Format(value) + ")");
  }

  // epsilon in [kMinEpsilon, 1): the range the chance math is tested over.
  void Epsilon(const std::string& path, double value) {
    if (!Finite(path, value)) return;
    if (!(value > 0.0 && value < 1.0)) Fail(path, "must be in (0, 1) (got " + Format(value) + ")");
    else if (value < kMinEpsilon) Fail(path, "must be at least " + Format(kMinEpsilon) + " (got " + Format(value) + ")");
  }
  bool Sigma(const std::string& path, double value) { return PositiveAtMost(path, value, kMinSigma, kMaxLength, "m"); }

 private:
  CappedErrors& errors_;
  const std::function<bool(const std::string&)>* skip_;
};

bool Inside(const Area& area, const Vec2& p) {
  return p.x() >= area.min.x() && p.x() <= area.max.x() && p.y() >= area.min.y() && p.y() <= area.max.y();
}

// Bodies that already touch at t = 0 are a collision before any plan, and each such pair is an
// error. A fleet stacked at one point has K (K - 1) / 2 of them (12.5 million for 5,000), so the
// first kMaxErrorsPerKind, in the order of the double loop over i < j, are listed and the rest
// counted. UAVs with the same start and radius form one site, whose C(m, 2) pairs are counted
// without a test; the pairs between sites come from an R-tree of their boxes. A stacked fleet
// thus costs O(K log K); a cluster of distinct overlapping starts, one test per candidate pair,
// at most kOverlapTestBudget of them.
constexpr long long kOverlapTestBudget = 20000000;

namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;
using RtreePoint = internal::geometry::Point;
using RtreeBox = internal::geometry::Box;
using RtreeEntry = std::pair<RtreeBox, int>;

struct Site {
  Vec2 start;
  double radius = 0.0;
  std::vector<int> members;  // UAV indices, ascending
};

bool SitesOverlap(const Site& a, const Site& b) { return (a.start - b.start).norm() < a.radius + b.radius; }

// A superset box: the slack, far above rounding and far below any radius that matters, keeps a
// pair whose distance rounds below r_a + r_b from falling outside it.
RtreeBox BoxOf(const Site& site) {
  const double half = site.radius + 1e-12 * (site.radius + std::abs(site.start.x()) + std::abs(site.start.y()));
  return {RtreePoint(site.start.x() - half, site.start.y() - half), RtreePoint(site.start.x() + half, site.start.y() + half)};
}

void CheckStartOverlaps(const std::vector<UavSpec>& uavs, std::vector<FieldError>& errors) {
  std::vector<int> order;
  for (std::size_t i = 0; i < uavs.size(); ++i) {
    const UavSpec& u = uavs[i];
    if (u.radius > 0 && std::isfinite(u.radius) && u.start.allFinite()) order.push_back(static_cast<int>(i));
  }
  if (order.size() < 2) return;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const UavSpec &u = uavs[static_cast<std::size_t>(a)], &v = uavs[static_cast<std::size_t>(b)];
    return std::tie(u.start.x(), u.start.y(), u.radius, a) < std::tie(v.start.x(), v.start.y(), v.radius, b);
  });
  std::vector<Site> sites;
  std::vector<int> site_of(uavs.size(), -1);
  for (int i : order) {
    const UavSpec& u = uavs[static_cast<std::size_t>(i)];
    if (sites.empty() || sites.back().start != u.start || sites.back().radius != u.radius) sites.push_back({u.start, u.radius, {}});
    sites.back().members.push_back(i);
    site_of[static_cast<std::size_t>(i)] = static_cast<int>(sites.size()) - 1;
  }
  std::vector<RtreeEntry> entries;
  entries.reserve(sites.size());
  for (std::size_t g = 0; g < sites.size(); ++g) entries.emplace_back(BoxOf(sites[g]), static_cast<int>(g));
  const bgi::rtree<RtreeEntry, bgi::rstar<16>> tree(entries.begin(), entries.end());  // packed: O(S log S)

  // The count: C(m, 2) inside each site, m_g m_h for each overlapping pair of sites.
  long long pairs = 0, tests = 0;
  bool complete = true;
  for (const Site& site : sites) pairs += static_cast<long long>(site.members.size()) * (static_cast<long long>(site.members.size()) - 1) / 2;
  for (std::size_t g = 0; g < sites.size() && complete; ++g)
    for (auto it = tree.qbegin(bgi::intersects(entries[g].first)); it != tree.qend(); ++it) {
      if (++tests > kOverlapTestBudget) {
        complete = false;
        break;
      }
      const auto h = static_cast<std::size_t>(it->second);
      if (h > g && SitesOverlap(sites[g], sites[h]))
        pairs += static_cast<long long>(sites[g].members.size()) * static_cast<long long>(sites[h].members.size());
    }

  // The listed pairs: the first ones (i, j), i < j, by i then j.
  long long listed = 0;
  tests = 0;
  std::vector<int> partners;
  for (std::size_t i = 0; i < uavs.size() && listed < kMaxErrorsPerKind && tests <= kOverlapTestBudget; ++i) {
    const int g = site_of[i];
    if (g < 0) continue;
    const auto need = static_cast<std::size_t>(kMaxErrorsPerKind - listed);
    partners.clear();
    // The first `need` members after i of each overlapping site, i's own included.
    const auto take = [&](const Site& site) {
      auto from = std::upper_bound(site.members.begin(), site.members.end(), static_cast<int>(i));
      for (std::size_t n = 0; from != site.members.end() && n < need; ++from, ++n) partners.push_back(*from);
    };
    for (auto it = tree.qbegin(bgi::intersects(entries[static_cast<std::size_t>(g)].first)); it != tree.qend(); ++it) {
      if (++tests > kOverlapTestBudget) break;
      if (it->second == g || SitesOverlap(sites[static_cast<std::size_t>(g)], sites[static_cast<std::size_t>(it->second)]))
        take(sites[static_cast<std::size_t>(it->second)]);
    }
    std::sort(partners.begin(), partners.end());
    if (partners.size() > need) partners.resize(need);
    for (int j : partners) {
      const std::string at = "uavs[" + std::to_string(j) + "].start";
      errors.push_back({at, at + " overlaps uavs[" + std::to_string(i) + "] (" + QuotedId(uavs[i].id) +
                                "): starts closer than r_a + r_b"});
    }
    listed += static_cast<long long>(partners.size());
  }
  if (complete && pairs == listed) return;
  std::string message = "uavs has " + std::string(complete ? "" : "at least ") + std::to_string(std::max(0LL, pairs - listed)) +
                        " more pairs of overlapping starts, not listed (at most " + std::to_string(kMaxErrorsPerKind) + " are";
  if (!complete) message += "; counting stopped after " + std::to_string(kOverlapTestBudget) + " candidate pairs";
  errors.push_back({"uavs", message + ")"});
}

struct UavChecked {
  bool start = false, target = false, speed = false, radius = false;  // each finite and within its bounds
  std::vector<bool> waypoints;                                          // each position's
};

// A UAV's own fields; `ids` (when given) collects the ids seen so far, to refuse a repeat.
UavChecked CheckUav(Checker& check, const UavSpec& u, const std::string& at, std::set<std::string>* ids) {
  if (u.id.empty()) check.Fail(at + ".id", "must be a non-empty string");
  else if (ids && !ids->insert(u.id).second) check.Fail(at + ".id", "must be unique (" + QuotedId(u.id) + " repeats)");
  UavChecked ok;
  ok.start = check.FinitePoint(at + ".start", u.start);
  if (!u.has_target && u.cooperative) check.Fail(at + ".target", "is required: a cooperative UAV flies to its target");
  ok.target = u.has_target && check.FinitePoint(at + ".target", u.target);
  ok.radius = check.PositiveAtMost(at + ".radius", u.radius, 0.0, kMaxLength, "m");
  check.Sigma(at + ".sigma", u.sigma);
  ok.speed = check.PositiveAtMost(at + ".v_max", u.v_max, 0.0, kMaxSpeed, "m/s");
  if (!u.wind.isZero() && check.FinitePoint(at + ".wind", u.wind) && u.wind.norm() > kMaxSpeed)
    check.Fail(at + ".wind", "must have a speed of at most 1000 m/s");
  if (u.lost_link && !u.cooperative)
    check.Fail(at + ".lost_link", "is for a cooperative UAV: a non-cooperative one flies its own path already");
  if (u.waypoints.size() > static_cast<std::size_t>(kMaxWaypoints))
    check.Fail(at + ".waypoints", "must list at most " + std::to_string(kMaxWaypoints) + " waypoints (got " +
                                      std::to_string(u.waypoints.size()) + ")");
  ok.waypoints.assign(u.waypoints.size(), false);
  for (std::size_t j = 0; j < u.waypoints.size() && j < static_cast<std::size_t>(kMaxWaypoints); ++j) {
    const std::string w = at + ".waypoints[" + std::to_string(j) + "]";
    ok.waypoints[j] = check.FinitePoint(w + ".position", u.waypoints[j].position);
    check.PositiveAtMost(w + ".tolerance", u.waypoints[j].tolerance, 0.0, kMaxLength, "m");
  }
  return ok;
}

// 3D starts closer than r_a + r_b in space: a sweep along x (sorted), O(K log K) for a spread
// fleet. Listed as the 2D check lists them, up to kMaxErrorsPerKind, then counted.
void CheckStartOverlaps3(const std::vector<UavSpec>& uavs, std::vector<FieldError>& errors) {
  std::vector<int> order;
  double largest = 0.0;
  for (std::size_t i = 0; i < uavs.size(); ++i) {
    const UavSpec& u = uavs[i];
    if (u.radius > 0 && std::isfinite(u.radius) && u.start.allFinite() && std::isfinite(u.start_z)) {
      order.push_back(static_cast<int>(i));
      largest = std::max(largest, u.radius);
    }
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return std::tie(uavs[static_cast<std::size_t>(a)].start.x(), a) < std::tie(uavs[static_cast<std::size_t>(b)].start.x(), b);
  });
  std::vector<std::pair<int, int>> found;  // (j, i), i < j
  long long pairs = 0, tests = 0;
  for (std::size_t m = 0; m < order.size() && tests <= kOverlapTestBudget; ++m) {
    const UavSpec& a = uavs[static_cast<std::size_t>(order[m])];
    for (std::size_t n = m + 1; n < order.size() && ++tests <= kOverlapTestBudget; ++n) {
      const UavSpec& b = uavs[static_cast<std::size_t>(order[n])];
      if (b.start.x() - a.start.x() >= a.radius + largest) break;
      const double distance = std::hypot((a.start - b.start).norm(), a.start_z - b.start_z);
      if (!(distance < a.radius + b.radius)) continue;
      ++pairs;
      found.emplace_back(std::max(order[m], order[n]), std::min(order[m], order[n]));
    }
  }
  std::sort(found.begin(), found.end(), [](const auto& x, const auto& y) { return std::tie(x.second, x.first) < std::tie(y.second, y.first); });
  const long long listed = std::min<long long>(pairs, kMaxErrorsPerKind);
  for (long long n = 0; n < listed; ++n) {
    const auto [j, i] = found[static_cast<std::size_t>(n)];
    const std::string at = "uavs[" + std::to_string(j) + "].start";
    errors.push_back({at, at + " overlaps uavs[" + std::to_string(i) + "] (" + QuotedId(uavs[static_cast<std::size_t>(i)].id) +
                              "): starts closer than r_a + r_b"});
  }
  const bool complete = tests <= kOverlapTestBudget;
  if (complete && pairs == listed) return;
  std::string message = "uavs has " + std::string(complete ? "" : "at least ") + std::to_string(pairs - listed) +
                        " more pairs of overlapping starts, not listed (at most " + std::to_string(kMaxErrorsPerKind) + " are";
  if (!complete) message += "; counting stopped after " + std::to_string(kOverlapTestBudget) + " candidate pairs";
  errors.push_back({"uavs", message + ")"});
}

// What a UAV of a 3D scenario may not use, at `at` ("uavs[3]", "join[0]").
void CheckUavTwoDimensionalOnly(Checker& check, const PlannerSettings& p, const UavSpec& u, const std::string& at) {
  const std::string later = " is not available in 3D yet";
  if (!u.cooperative) check.Fail(at + ".cooperative", "false (non-cooperative UAVs)" + later);
  // The world flies a lost link's own path in the plane only.
  if (u.lost_link) check.Fail(at + ".lost_link", "true" + later);
  // qp in 3D steers to the target alone: the route rule matches waypoints in the plane.
  if (p.method == PlannerMethod::kQp && !u.waypoints.empty())
    check.Fail(at + ".waypoints", "with planner.method \"qp\"" + later + " (\"none\" flies them)");
}

// What a 3D scenario may not use yet: each names its field (docs/method.md, "Three dimensions").
void CheckTwoDimensionalOnly(Checker& check, const Scenario& s) {
  const PlannerSettings& p = s.planner;
  const std::string later = " is not available in 3D yet";
  if (p.method != PlannerMethod::kNone && p.method != PlannerMethod::kQp)
    check.Fail("planner.method", "\"" + std::string(AsString(p.method)) + "\"" + later + "; a 3D scenario flies with \"qp\" or \"none\"");
  const bool qp = p.method == PlannerMethod::kQp;
  // qp in 3D always holds a pair inside its ball by the no-closing row (its last stage needs it).
  if (qp && !p.rules.no_closing_rows) check.Fail("planner.rules.no_closing_rows", "false" + later + " with qp");
  if (p.uncertainty == UncertaintySource::kFilter) check.Fail("planner.uncertainty", "\"filter\"" + later);
  if (p.chance_formula == ChanceFormula::kPaperQ2) check.Fail("planner.chance_formula", "\"paper-q2\"" + later);
  if (p.separation == SeparationForm::kPaperL1) check.Fail("planner.separation", "\"paper-l1\"" + later);
  if (p.miqp_solver == MiqpSolver::kBonmin) check.Fail("planner.miqp_solver", "\"bonmin\"" + later);
  if (s.filter.fix_monitor) check.Fail("filter.fix_monitor", "true" + later);
  // The budget re-plans through the 2D rows' epsilon; the 3D balls are sized once per step.
  if (s.risk.mission) check.Fail("risk.mission", "(a mission budget)" + later);
  // Routes' legs are matched in the plane.
  if (p.rules.opposed_flows) check.Fail("planner.rules.opposed_flows", "true" + later);
  for (std::size_t i = 0; i < s.uavs.size(); ++i) CheckUavTwoDimensionalOnly(check, p, s.uavs[i], "uavs[" + std::to_string(i) + "]");
}

// A UAV's own fields in a 3D scenario, at `at`: its altitudes inside the band (when it is sound)
// and its vertical limits. A session's start is not flown from (the first fix is), so it is left.
void CheckUavThreeDimensional(Checker& check, const AltitudeBand* band, const UavSpec& u, const std::string& at,
                              ValidationScope scope) {
  const auto inside = [&](const std::string& path, double z) {
    if (!check.Coordinate(path, z) || !band) return;
    if (z < band->min || z > band->max)
      check.Fail(path, "must lie inside altitude [" + Format(band->min) + ", " + Format(band->max) + "] m (got " + Format(z) + ")");
  };
  if (scope == ValidationScope::kMission) inside(at + ".start[2]", u.start_z);
  if (u.has_target) inside(at + ".target[2]", u.target_z);
  for (std::size_t j = 0; j < u.waypoints.size() && j < static_cast<std::size_t>(kMaxWaypoints); ++j)
    inside(at + ".waypoints[" + std::to_string(j) + "].position[2]", u.waypoints[j].z);
  if (u.sigma_vertical) check.Sigma(at + ".sigma_vertical", *u.sigma_vertical);
  check.PositiveAtMost(at + ".v_max_vertical", u.v_max_vertical, 0.0, kMaxSpeed, "m/s");
  if (check.Finite(at + ".wind[2]", u.wind_z) && std::abs(u.wind_z) > kMaxSpeed)
    check.Fail(at + ".wind[2]", "must be at most 1000 m/s in magnitude");
}

// A 3D scenario's own fields: the band, and each UAV's altitudes inside it and vertical limits.
// Returns whether the band is sound.
bool CheckThreeDimensional(Checker& check, const Scenario& s, ValidationScope scope) {
  bool band = false;
  if (!s.altitude) {
    check.Fail("altitude", "is required in a 3D scenario: {\"min\": m, \"max\": m}, the floor and ceiling of the airspace");
  } else {
    band = check.Coordinate("altitude.min", s.altitude->min) & check.Coordinate("altitude.max", s.altitude->max);
    if (band && !(s.altitude->min < s.altitude->max)) {
      check.Fail("altitude.max", "must exceed altitude.min (got min " + Format(s.altitude->min) + ", max " + Format(s.altitude->max) + ")");
      band = false;
    }
  }
  for (std::size_t i = 0; i < s.uavs.size(); ++i)
    CheckUavThreeDimensional(check, band ? &*s.altitude : nullptr, s.uavs[i], "uavs[" + std::to_string(i) + "]", scope);
  if (s.separation) {
    check.PositiveAtMost("separation.horizontal", s.separation->horizontal, 0.0, kMaxLength, "m");
    check.PositiveAtMost("separation.vertical", s.separation->vertical, 0.0, kMaxLength, "m");
  }
  return band;
}

using GeoPoint = internal::geometry::Point;
using GeoPolygon = internal::geometry::Polygon;
using GeoRing = GeoPolygon::ring_type;

GeoRing GeoRingOf(const Ring& ring) {
  GeoRing out;
  out.reserve(ring.size() + 1);
  for (const Vec2& v : ring) out.emplace_back(v.x(), v.y());
  return out;
}

// Why Boost.Geometry finds the polygon invalid (orientation and closure set first), or "".
std::string Invalidity(GeoPolygon polygon) {
  bg::correct(polygon);
  std::string why;
  if (bg::is_valid(polygon, why)) return {};
  return why;
}

bool CheckRing(Checker& check, const Ring& ring, const std::string& at) {
  if (ring.size() > static_cast<std::size_t>(kMaxRingVertices)) {
    check.Fail(at, "must have at most " + std::to_string(kMaxRingVertices) + " vertices (got " + std::to_string(ring.size()) + ")");
    return false;
  }
  bool ok = true;
  for (std::size_t i = 0; i < ring.size(); ++i) ok &= check.FinitePoint(at + "[" + std::to_string(i) + "]", ring[i]);
  if (!ok) return false;
  std::vector<std::pair<double, double>> distinct;
  distinct.reserve(ring.size());
  for (const Vec2& v : ring) distinct.emplace_back(v.x(), v.y());
  std::sort(distinct.begin(), distinct.end());
  const auto count = std::unique(distinct.begin(), distinct.end()) - distinct.begin();
  if (count < 3) {
    check.Fail(at, "must have at least 3 distinct vertices (got " + std::to_string(count) + ")");
    return false;
  }
  double area2 = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2& a = ring[i];
    const Vec2& b = ring[(i + 1) % ring.size()];
    area2 += a.x() * b.y() - b.x() * a.y();
  }
  // Collinear vertices enclose nothing; a crossing ring's lobes may also cancel to zero area, but
  // the crossing is its fault.
  const Vec2& v0 = ring.front();
  const Vec2& v1 = *std::find_if(ring.begin(), ring.end(), [&](const Vec2& v) { return v != v0; });
  const bool collinear = std::all_of(ring.begin(), ring.end(), [&](const Vec2& v) {
    return (v1 - v0).x() * (v - v0).y() - (v1 - v0).y() * (v - v0).x() == 0.0;
  });
  GeoPolygon alone;
  alone.outer() = GeoRingOf(ring);
  if (const std::string why = collinear ? std::string() : Invalidity(alone); !why.empty()) {
    check.Fail(at, "must be a simple ring (not self-intersecting): " + why);
    return false;
  }
  if (collinear || !(area2 != 0.0)) {
    check.Fail(at, "must enclose a non-zero area (got " + std::to_string(count) + " distinct collinear vertices)");
    return false;
  }
  return true;
}

// Holes checked one by one against the outer ring, to name the one at fault, up to this many.
constexpr std::size_t kHolesDiagnosed = 100;

bool CheckObstacleShape(Checker& check, const Obstacle& o, const std::string& at) {
  if (o.shape == ObstacleShape::kCircle) {
    const bool center = check.FinitePoint(at + ".circle.center", o.center);
    return check.PositiveAtMost(at + ".circle.radius", o.radius, 0.0, kMaxLength, "m") && center;
  }
  bool rings = CheckRing(check, o.outer, at + ".polygon");
  for (std::size_t h = 0; h < o.holes.size(); ++h)
    rings &= CheckRing(check, o.holes[h], at + ".holes[" + std::to_string(h) + "]");
  if (!rings || o.holes.empty()) return rings;
  GeoPolygon whole;
  whole.outer() = GeoRingOf(o.outer);
  for (const Ring& hole : o.holes) whole.inners().push_back(GeoRingOf(hole));
  const std::string why = Invalidity(whole);
  if (why.empty()) return true;
  // Name the hole that is outside the outer ring or crosses it; else the holes cross each other.
  for (std::size_t h = 0; h < o.holes.size() && h < kHolesDiagnosed; ++h) {
    GeoPolygon pair;
    pair.outer() = whole.outer();
    pair.inners().push_back(GeoRingOf(o.holes[h]));
    if (const std::string alone = Invalidity(pair); !alone.empty()) {
      check.Fail(at + ".holes[" + std::to_string(h) + "]", "must lie inside polygon without crossing it: " + alone);
      return false;
    }
  }
  check.Fail(at + ".holes", "must lie inside polygon without crossing it or each other: " + why);
  return false;
}

// Obstacles: names, shapes and caps. Returns, for each obstacle, whether its geometry is sound,
// so that the UAVs' points are checked against those only.
std::vector<bool> CheckObstacles(Checker& check, const Scenario& s, const ValidationLimits& limits) {
  std::vector<bool> sound(s.obstacles.size(), false);
  if (s.obstacle_epsilon) check.Epsilon("obstacle_epsilon", *s.obstacle_epsilon);
  long long vertices = 0;
  for (const Obstacle& o : s.obstacles) {
    if (o.shape != ObstacleShape::kPolygon) continue;
    vertices += static_cast<long long>(o.outer.size());
    for (const Ring& hole : o.holes) vertices += static_cast<long long>(hole.size());
  }
  bool capped = false;
  if (static_cast<long long>(s.obstacles.size()) > limits.max_obstacles) {
    check.Fail("obstacles", "must list at most " + std::to_string(limits.max_obstacles) + " obstacles (got " +
                                std::to_string(s.obstacles.size()) + ")");
    capped = true;
  }
  if (vertices > limits.max_obstacle_vertices) {
    check.Fail("obstacles", "must have at most " + std::to_string(limits.max_obstacle_vertices) +
                                " vertices over all rings (got " + std::to_string(vertices) + ")");
    capped = true;
  }
  // Past a cap the geometry is not examined: its cost is what the cap bounds.
  if (capped) return sound;
  std::set<std::string> names;
  for (std::size_t k = 0; k < s.obstacles.size(); ++k) {
    const Obstacle& o = s.obstacles[k];
    const std::string at = "obstacles[" + std::to_string(k) + "]";
    if (o.name.empty()) check.Fail(at + ".name", "must be a non-empty string");
    else if (!names.insert(o.name).second) check.Fail(at + ".name", "must be unique (" + QuotedId(o.name) + " repeats)");
    bool ok = CheckObstacleShape(check, o, at);
    check.NonNegative(at + ".buffer", o.buffer);
    check.AtMost(at + ".buffer", o.buffer, kMaxLength, "m");
    ok &= std::isfinite(o.buffer) && o.buffer >= 0.0 && o.buffer <= kMaxLength;
    const bool lower = !o.lower || check.Finite(at + ".lower", *o.lower);
    const bool upper = !o.upper || check.Finite(at + ".upper", *o.upper);
    if (o.lower && o.upper && lower && upper && !(*o.lower < *o.upper))
      check.Fail(at + ".upper", "must exceed lower (got lower " + Format(*o.lower) + ", upper " + Format(*o.upper) + ")");
    sound[k] = ok;
  }
  return sound;
}

// A name as the obstacle messages quote it.
std::string Quoted(const std::string& name) {
  std::string q = QuotedId(name);
  q.front() = '\'';
  q.back() = '\'';
  return q;
}

// The UAV points (start, target, waypoints) inside an obstacle grown by its buffer plus the UAV's
// radius: one error per point and obstacle. The map of the sound obstacles makes each point
// O(log n) plus the obstacles whose boxes hold it.
// 3D: the vertical margin a UAV of the fleet keeps over or under a prism (r + Phi^-1(1 - eps)
// sigma_vertical, the largest), which sets the prisms routes go round (RoutedPrisms); NaN when
// the fields it needs are unsound (their own checks name them).
double PrismRouteMargin(const Scenario& s) {
  const double eps = s.ObstacleEpsilon();
  if (!(eps > 0.0 && eps < 1.0)) return NAN;
  const double z = boost::math::quantile(boost::math::complement(boost::math::normal(), eps));
  double margin = 0.0;
  for (const UavSpec& u : s.uavs) {
    const double m = u.radius + z * u.SigmaVertical();
    if (!std::isfinite(m)) return NAN;
    margin = std::max(margin, m);
  }
  return margin;
}

class ObstacleClearance {
 public:
  ObstacleClearance(const Scenario& s, const std::vector<bool>& sound) {
    std::vector<Obstacle> kept;
    for (std::size_t k = 0; k < sound.size(); ++k)
      if (sound[k]) kept.push_back(s.obstacles[k]), index_.push_back(static_cast<int>(k));
    if (!kept.empty()) map_ = internal::ObstacleMap(kept);
  }

  /// `z`: the point's altitude in 3D, where a UAV over or under a prism is clear of it.
  void Check(Checker& check, const Scenario& s, const UavSpec& u, const std::string& path, const Vec2& p,
             std::optional<double> z = std::nullopt) {
    if (map_.empty()) return;
    map_.Candidates(p, p, u.radius, candidates_);
    for (int k : candidates_) {
      const Obstacle& o = map_.obstacle(k);
      if (!(map_.SignedDistance(k, p) < o.buffer + u.radius)) continue;
      if (z && !(*z > internal::PrismLow(o) - o.buffer - u.radius && *z < internal::PrismHigh(o) + o.buffer + u.radius))
        continue;
      check.Fail(path, "(" + Format(p.x()) + ", " + Format(p.y()) + ") of UAV " + Quoted(u.id) + " is inside obstacle " +
                           Quoted(s.obstacles[static_cast<std::size_t>(index_[static_cast<std::size_t>(k)])].name) +
                           " (grown by its " + Format(o.buffer) + " m buffer and the UAV's " + Format(u.radius) +
                           " m radius)");
    }
  }

 private:
  internal::ObstacleMap map_;
  std::vector<int> index_;  // map index -> scenario index
  std::vector<int> candidates_;
};


// Obstacles RouteMap can be built from: the obstacle checks report anything else by name.
bool RoutableObstacles(const std::vector<Obstacle>& obstacles) {
  const auto point_ok = [](const Vec2& p) { return p.allFinite() && p.cwiseAbs().maxCoeff() <= kMaxCoordinate; };
  const auto ring_ok = [&](const Ring& r) { return r.size() >= 3 && std::all_of(r.begin(), r.end(), point_ok); };
  return std::all_of(obstacles.begin(), obstacles.end(), [&](const Obstacle& o) {
    if (!(std::isfinite(o.buffer) && o.buffer >= 0.0 && o.buffer <= kMaxLength)) return false;
    if (o.shape == ObstacleShape::kCircle) return point_ok(o.center) && o.radius > 0.0 && o.radius <= kMaxLength;
    return ring_ok(o.outer) && std::all_of(o.holes.begin(), o.holes.end(), ring_ok);
  });
}

// Every target and waypoint must be reachable from the point before it (mission: from the start;
// session, whose start is optional: from the first waypoint on) around the obstacles, with the
// UAV's radius as clearance. One RouteMap per distinct radius. A point already reported (inside
// an obstacle, say) is left to that error.
void CheckReachability(const Scenario& s, ValidationScope scope, const std::vector<FieldError>& reported,
                       const std::function<bool(const std::string&)>& already_reported, Checker& check) {
  if (s.obstacles.empty() || !RoutableObstacles(s.obstacles)) return;
  // 3D: routes go round the prisms the fleet cannot pass over or under, as the controller's.
  std::vector<Obstacle> routed_prisms;
  if (s.dimensions == 3) {
    const double margin = PrismRouteMargin(s);
    if (!s.altitude || !std::isfinite(margin)) return;
    routed_prisms = internal::RoutedPrisms(s.obstacles, *s.altitude, margin);
    if (routed_prisms.empty()) return;
  }
  const std::vector<Obstacle>& obstacles = s.dimensions == 3 ? routed_prisms : s.obstacles;
  std::set<std::string> skip;
  for (const FieldError& e : reported) {
    if (e.path.rfind("obstacles", 0) == 0) return;
    skip.insert(e.path);
  }
  const auto usable = [&](const std::string& path, const Vec2& p) {
    return p.allFinite() && p.cwiseAbs().maxCoeff() <= kMaxCoordinate && !skip.count(path) &&
           !(already_reported && already_reported(path));
  };
  // A point beyond every obstacle: what cannot reach it is enclosed.
  Vec2 far = Vec2::Constant(-kMaxCoordinate);
  for (const Obstacle& o : obstacles) {  // miter joins reach at most 3 times the growth out
    if (o.shape == ObstacleShape::kCircle) far = far.cwiseMax(o.center + Vec2::Constant(2.0 * (o.radius + o.buffer)));
    for (const Vec2& v : o.outer) far = far.cwiseMax(v + Vec2::Constant(4.0 * o.buffer));
  }
  std::map<double, internal::RouteMap> maps;
  for (std::size_t i = 0; i < s.uavs.size(); ++i) {
    const UavSpec& u = s.uavs[i];
    if (!(u.radius > 0.0 && u.radius <= kMaxLength)) continue;
    const std::string at = "uavs[" + std::to_string(i) + "]";
    std::vector<std::pair<std::string, Vec2>> chain;
    if (scope == ValidationScope::kMission) chain.emplace_back(at + ".start", u.start);
    for (std::size_t j = 0; j < u.waypoints.size(); ++j)
      chain.emplace_back(at + ".waypoints[" + std::to_string(j) + "].position", u.waypoints[j].position);
    if (u.has_target) chain.emplace_back(at + ".target", u.target);
    if (chain.size() < 2 || !std::all_of(chain.begin(), chain.end(), [&](const auto& c) { return usable(c.first, c.second); }))
      continue;
    auto map = maps.find(u.radius);
    if (map == maps.end()) {
      try {
        map = maps.emplace(u.radius, internal::RouteMap(obstacles, u.radius)).first;
      } catch (const std::exception&) {
        return;  // geometry Boost refuses (a self-intersecting ring): the obstacle checks name it
      }
    }
    const Vec2 outside = far + Vec2::Constant(4.0 * u.radius + 1.0);
    for (std::size_t k = 1; k < chain.size(); ++k) {
      const auto& [from_path, from] = chain[k - 1];
      const auto& [to_path, to] = chain[k];
      if (map->second.Route(from, to)) continue;
      const bool to_enclosed = !map->second.Route(to, outside);
      const Vec2& enclosed = to_enclosed ? to : from;
      const int nearest = map->second.NearestObstacle(enclosed);
      const std::string name = nearest < 0 ? "?" : QuotedId(obstacles[static_cast<std::size_t>(nearest)].name);
      check.Fail(to_path, "of UAV " + QuotedId(u.id) + " cannot be reached" +
                              (to_enclosed ? ": obstacle " + name + " encloses it"
                                           : " from " + from_path + ": obstacle " + name + " encloses " + from_path));
      break;
    }
  }
}

}  // namespace

void CappedErrors::Add(FieldError error) {
  std::string kind = KindOf(error.path);
  auto [at, added] = index_.try_emplace(std::move(kind), kinds_.size());
  if (added) kinds_.push_back({at->first, 0});
  if (++kinds_[at->second].count <= kMaxErrorsPerKind) errors_.push_back(std::move(error));
}

void CappedErrors::Close() {
  for (const Kind& kind : kinds_) {
    if (kind.count <= kMaxErrorsPerKind) continue;
    const std::string array = kind.name.substr(0, kind.name.find('['));
    errors_.push_back({array, array + " has " + std::to_string(kind.count - kMaxErrorsPerKind) + " more errors on " +
                                  kind.name + ", not listed (at most " + std::to_string(kMaxErrorsPerKind) +
                                  " of each kind are)"});
  }
  kinds_.clear();
  index_.clear();
}

std::vector<FieldError> Validate(const Scenario& s, const ValidationLimits& limits) { return Validate(s, limits, {}); }

std::vector<FieldError> Validate(const Scenario& s, const ValidationLimits& limits,
                                 const std::function<bool(const std::string& path)>& already_reported,
                                 ValidationScope scope) {
  std::vector<FieldError> errors;
  CappedErrors capped(errors);
  Checker check(capped, &already_reported);

  check.Epsilon("epsilon", s.epsilon);
  if (s.risk.mission) {
    check.Epsilon("risk.mission", *s.risk.mission);
    if (s.epsilon_set || s.obstacle_epsilon)
      check.Fail("risk.mission", "is exclusive with epsilon and obstacle_epsilon: the budget sets each step's epsilon");
  }
  const bool tau_ok = check.PositiveAtMost("tau", s.tau, kMinTau, kMaxTau, "s");
  const bool steps_ok = s.max_steps >= 1 && s.max_steps <= limits.max_steps;
  check.IntRange("max_steps", s.max_steps, 1, limits.max_steps);
  check.NonNegative("arrival_tolerance", s.arrival_tolerance);
  check.AtMost("arrival_tolerance", s.arrival_tolerance, kMaxLength, "m");
  check.IntRange("stall_steps", s.stall_steps, 1, 1000000);
  if (s.step_deadline && scope == ValidationScope::kMission)
    check.Fail("step_deadline", "is for live sessions only: a mission keeps its deterministic budgets");
  else if (s.step_deadline)
    check.PositiveAtMost("step_deadline", *s.step_deadline, kMinStepDeadline, kMaxStepDeadline, "s");

  bool area_ok = false;
  if (s.area) {
    area_ok = check.FinitePoint("area.min", s.area->min) & check.FinitePoint("area.max", s.area->max);
    if (area_ok && !(s.area->max.x() > s.area->min.x() && s.area->max.y() > s.area->min.y())) {
      check.Fail("area.max", "must exceed area.min on both axes");
      area_ok = false;
    }
  }

  const PlannerSettings& p = s.planner;
  check.IntRange("planner.faces", p.faces, 3, 64);
  check.NonNegative("planner.margin", p.margin);
  check.AtMost("planner.margin", p.margin, kMaxLength, "m");
  if (p.step_time_limit) check.Positive("planner.step_time_limit", *p.step_time_limit);
  check.IntRange("planner.max_iterations", p.max_iterations, 1, 100000);
  check.IntRange("planner.node_limit", p.node_limit, 1, 10000000);
  check.IntRange("planner.tree_iteration_limit", p.tree_iteration_limit, 1, 100000000);
  if (p.miqp_solver == MiqpSolver::kBonmin && !HasBonmin())
    check.Fail("planner.miqp_solver", "\"bonmin\" is not in this build (ECASO_WITH_BONMIN=OFF); use \"branch-and-bound\"");
  if (check.Finite("planner.roundabout_deg", p.roundabout_deg) && (p.roundabout_deg < 0.0 || p.roundabout_deg >= 90.0))
    check.Fail("planner.roundabout_deg", "must be in [0, 90) (got " + Format(p.roundabout_deg) + ")");
  if (check.Finite("planner.look_ahead", p.look_ahead) && (p.look_ahead < 0.0 || p.look_ahead > kMaxLookAhead))
    check.Fail("planner.look_ahead", "must be in [0, " + Format(kMaxLookAhead) + "] s (got " + Format(p.look_ahead) + ")");
  check.NonNegative("filter.process_noise", s.filter.process_noise);
  check.AtMost("filter.process_noise", s.filter.process_noise, kMaxProcessNoise, "(m/s^2)^2");
  check.NonNegative("filter.intruder_process_noise", s.filter.intruder_process_noise);
  check.AtMost("filter.intruder_process_noise", s.filter.intruder_process_noise, kMaxProcessNoise, "(m/s^2)^2");
  check.IntRange("filter.preflight_fixes", s.filter.preflight_fixes, 1, kMaxPreflightFixes);

  if (s.uavs.empty()) check.Fail("uavs", "must list at least one UAV");
  if (static_cast<long long>(s.uavs.size()) > limits.max_uavs)
    check.Fail("uavs", "must list at most " + std::to_string(limits.max_uavs) + " UAVs (got " +
                           std::to_string(s.uavs.size()) + ")");

  const bool three_d = s.dimensions == 3;
  if (s.dimensions != 2 && s.dimensions != 3) check.Fail("dimensions", "must be 2 or 3 (got " + std::to_string(s.dimensions) + ")");
  if (three_d) {
    CheckThreeDimensional(check, s, scope);
    CheckTwoDimensionalOnly(check, s);
  } else {
    if (s.altitude) check.Fail("altitude", "is for 3D scenarios only (give starts and targets 3 coordinates)");
    if (s.separation)
      check.Fail("separation", "is for 3D scenarios only (the cylinder's vertical minimum needs altitudes; give starts and "
                               "targets 3 coordinates)");
    for (std::size_t i = 0; i < s.uavs.size(); ++i)
      if (s.uavs[i].sigma_vertical)
        check.Fail("uavs[" + std::to_string(i) + "].sigma_vertical", "is for 3D scenarios only (give starts and targets 3 coordinates)");
  }

  const std::vector<bool> sound = CheckObstacles(check, s, limits);
  ObstacleClearance clearance(s, sound);

  std::set<std::string> ids;
  for (std::size_t i = 0; i < s.uavs.size(); ++i) {
    const UavSpec& u = s.uavs[i];
    const std::string at = "uavs[" + std::to_string(i) + "]";
    const UavChecked checked = CheckUav(check, u, at, &ids);
    const bool start_ok = checked.start, target_ok = checked.target, speed_ok = checked.speed;
    if (checked.radius) {
      const auto height = [&](double z) { return three_d ? std::optional<double>(z) : std::nullopt; };
      if (scope == ValidationScope::kMission && start_ok) clearance.Check(check, s, u, at + ".start", u.start, height(u.start_z));
      if (target_ok) clearance.Check(check, s, u, at + ".target", u.target, height(u.target_z));
      for (std::size_t j = 0; j < checked.waypoints.size(); ++j)
        if (checked.waypoints[j])
          clearance.Check(check, s, u, at + ".waypoints[" + std::to_string(j) + "].position", u.waypoints[j].position,
                          height(u.waypoints[j].z));
    }
    if (scope == ValidationScope::kSession) continue;
    if (!u.has_target && !u.cooperative && u.waypoints.empty())
      check.Fail(at + ".target", "is required for a simulated non-cooperative UAV without waypoints: the world flies it "
                                 "along its waypoints, then to its target if given");
    if (area_ok && start_ok && !Inside(*s.area, u.start)) check.Fail(at + ".start", "must lie inside area");
    if (area_ok && target_ok && !Inside(*s.area, u.target)) check.Fail(at + ".target", "must lie inside area");
    for (std::size_t j = 0; j < checked.waypoints.size(); ++j)
      if (area_ok && checked.waypoints[j] && !Inside(*s.area, u.waypoints[j].position))
        check.Fail(at + ".waypoints[" + std::to_string(j) + "].position", "must lie inside area");
    // A hovering UAV may hold where it starts (a formation change); one that leaves must fly.
    const bool heights_ok = !three_d || (std::isfinite(u.start_z) && std::isfinite(u.target_z));
    const double apart = three_d ? std::hypot((u.start - u.target).norm(), u.target_z - u.start_z) : (u.start - u.target).norm();
    if (start_ok && target_ok && heights_ok && u.on_arrival == OnArrival::kLeave && apart <= s.arrival_tolerance)
      check.Fail(at + ".target", "must differ from start by more than arrival_tolerance");
    // Flying straight at v_max is the fastest way there; if even that needs more than max_steps,
    // the mission cannot complete, and that is known before it flies.
    else if (three_d && start_ok && target_ok && heights_ok && speed_ok && tau_ok && steps_ok && u.v_max_vertical > 0.0 &&
             u.v_max_vertical <= kMaxSpeed) {
      // Straight at both limits is the fastest way there: max(horizontal / v_max, vertical / v_max_vertical).
      const double flight = std::max((u.target - u.start).norm() / u.v_max, std::abs(u.target_z - u.start_z) / u.v_max_vertical);
      const double available = s.tau * s.max_steps;
      if (flight - s.arrival_tolerance / std::max(u.v_max, u.v_max_vertical) > available * (1.0 + 1e-9))
        check.Fail(at + ".target", "cannot be reached within max_steps: flying straight at v_max and v_max_vertical takes " +
                                       Format(flight) + " s, but max_steps x tau = " + std::to_string(s.max_steps) + " x " +
                                       Format(s.tau) + " s = " + Format(available) + " s");
    } else if (!three_d && start_ok && target_ok && speed_ok && tau_ok && steps_ok) {
      const double to_cover = (u.target - u.start).norm() - s.arrival_tolerance;
      const double reach = u.v_max * s.tau * s.max_steps;
      if (to_cover > reach * (1.0 + 1e-9))
        check.Fail(at + ".target", "cannot be reached within max_steps: " + Format(to_cover) +
                                       " m to cover, but max_steps x tau x v_max = " + std::to_string(s.max_steps) +
                                       " x " + Format(s.tau) + " s x " + Format(u.v_max) + " m/s = " + Format(reach) +
                                       " m");
    }
  }

  if (scope == ValidationScope::kMission && three_d) CheckStartOverlaps3(s.uavs, errors);
  else if (scope == ValidationScope::kMission) CheckStartOverlaps(s.uavs, errors);
  CheckReachability(s, scope, errors, already_reported, check);
  capped.Close();
  return errors;
}

std::vector<FieldError> ValidateUav(const UavSpec& uav, const std::string& path,
                                    const std::function<bool(const std::string& path)>& already_reported) {
  std::vector<FieldError> errors;
  CappedErrors capped(errors);
  Checker check(capped, &already_reported);
  CheckUav(check, uav, path, nullptr);
  capped.Close();
  return errors;
}

std::vector<FieldError> ValidateSessionUav(const UavSpec& uav, const std::string& path, const Scenario& session,
                                           const std::function<bool(const std::string& path)>& already_reported) {
  std::vector<FieldError> errors;
  CappedErrors capped(errors);
  Checker check(capped, &already_reported);
  CheckUav(check, uav, path, nullptr);
  if (session.dimensions == 3) {
    const bool band = session.altitude && std::isfinite(session.altitude->min) && std::isfinite(session.altitude->max) &&
                      session.altitude->min < session.altitude->max;
    CheckUavThreeDimensional(check, band ? &*session.altitude : nullptr, uav, path, ValidationScope::kSession);
    CheckUavTwoDimensionalOnly(check, session.planner, uav, path);
  }
  capped.Close();
  return errors;
}

std::vector<FieldError> ValidateSafetyDistance(const SafetyDistanceInput& input, const SafetyDistanceFieldNames& names) {
  std::vector<FieldError> errors;
  CappedErrors capped(errors);
  Checker check(capped);
  if (input.epsilon) check.Epsilon(names.epsilon, *input.epsilon);
  if (input.sigma_a) check.Sigma(names.sigma_a, *input.sigma_a);
  if (input.sigma_b) check.Sigma(names.sigma_b, *input.sigma_b);
  if (input.d_th) check.PositiveAtMost(names.d_th, *input.d_th, 0.0, kMaxLength, "m");
  capped.Close();
  return errors;
}

}  // namespace ecaso

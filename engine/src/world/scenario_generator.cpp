#include "ecaso/scenario_generator.h"

#include "ecaso/mission.h"
#include "step/spatial_grid.h"
#include "ecaso/validation.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

namespace ecaso {
namespace {

// Each point is redrawn at most this often. At 400 m^2 a UAV the 3 m exclusion discs cover under
// 2 % of the square and the side / 3 rule rejects at most ~70 % of draws, so this never binds
// unless the code is wrong; it turns a bug into an error instead of a hang.
constexpr int kMaxDraws = 100000;

// A uniform double in [0, 1) from the top 53 bits: the same on every standard library, unlike
// std::uniform_real_distribution, whose algorithm is implementation-defined.
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

std::string Id(int index, int count) {
  const int width = static_cast<int>(std::to_string(count).size());
  std::string digits = std::to_string(index + 1);
  return "U" + std::string(static_cast<std::size_t>(std::max(0, width - static_cast<int>(digits.size()))), '0') + digits;
}

// Incremental rejection sampling: accepted points live in a grid of cells of twice the spacing
// (about 3.6 UAVs a cell at this density, so the grid stays small), and a draw checks only the
// 3 x 3 cells around it.
class SpacedSampler {
 public:
  SpacedSampler(int count, double side) {
    accepted_.reserve(static_cast<std::size_t>(count));
    cells_x_ = static_cast<std::int64_t>(std::ceil(side / kCell)) + 1;
    cells_.assign(static_cast<std::size_t>(cells_x_ * cells_x_), {});
  }

  bool FarFromAccepted(const Vec2& p) const {
    const std::int64_t cx = Cell(p.x()), cy = Cell(p.y());
    for (std::int64_t x = std::max<std::int64_t>(0, cx - 1); x <= std::min(cells_x_ - 1, cx + 1); ++x)
      for (std::int64_t y = std::max<std::int64_t>(0, cy - 1); y <= std::min(cells_x_ - 1, cy + 1); ++y)
        for (int j : cells_[static_cast<std::size_t>(x * cells_x_ + y)])
          if ((accepted_[static_cast<std::size_t>(j)] - p).norm() < kGeneratedSpacing) return false;
    return true;
  }

  void Accept(const Vec2& p) {
    cells_[static_cast<std::size_t>(Cell(p.x()) * cells_x_ + Cell(p.y()))].push_back(static_cast<int>(accepted_.size()));
    accepted_.push_back(p);
  }

  const std::vector<Vec2>& Accepted() const { return accepted_; }

 private:
  static constexpr double kCell = 2.0 * kGeneratedSpacing;

  std::int64_t Cell(double coordinate) const {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(coordinate / kCell), 0, cells_x_ - 1);
  }

  std::int64_t cells_x_ = 1;
  std::vector<std::vector<int>> cells_;
  std::vector<Vec2> accepted_;
};

Scenario Base(const GeneratorSettings& settings, const std::string& name) {
  Scenario s;
  s.name = name;
  s.seed = settings.seed;
  s.planner.method = settings.method;
  s.uavs.resize(static_cast<std::size_t>(settings.uavs));
  for (int k = 0; k < settings.uavs; ++k) {
    UavSpec& u = s.uavs[static_cast<std::size_t>(k)];
    u.id = Id(k, settings.uavs);
    u.sigma = settings.sigma;
  }
  return s;
}

// Enough for the fleet to land with room to spare, and no more: a result's worst case is every
// UAV flying every step.
int FittedMaxSteps(const Scenario& s) {
  const double steps = kGeneratedStepsPerBound * TimeBoundSteps(s.uavs, s.tau) + kGeneratedExtraSteps;
  return static_cast<int>(std::min(steps, static_cast<double>(ValidationLimits{}.max_steps)));
}

// A block is kept by its bounding circle: blocks whose circles stay kGeneratedObstacleGap apart
// leave streets between them, so no free point is ever enclosed.
struct Block {
  Vec2 centre;
  double bound;  // bounding circle's radius, m
};

std::optional<std::vector<Block>> Blocks(const GeneratorSettings& settings, double side, Scenario& s) {
  std::vector<Block> blocks;
  // Its own stream: the UAVs' draws do not depend on how many blocks were rejected.
  std::mt19937_64 rng(settings.seed ^ 0x9e3779b97f4a7c15ULL);
  for (int k = 0; k < settings.obstacles; ++k) {
    for (int draws = 0;; ++draws) {
      if (draws > kMaxDraws) return std::nullopt;
      const double w = 6.0 + 8.0 * Uniform01(rng), h = 6.0 + 8.0 * Uniform01(rng);
      const double heading = M_PI * Uniform01(rng);
      const Vec2 centre(side * Uniform01(rng), side * Uniform01(rng));
      const Block block{centre, 0.5 * std::hypot(w, h)};
      const bool clear = std::all_of(blocks.begin(), blocks.end(), [&](const Block& other) {
        return (other.centre - centre).norm() >= other.bound + block.bound + kGeneratedObstacleGap;
      });
      if (!clear) continue;
      blocks.push_back(block);
      Obstacle o;
      o.name = "block-" + std::to_string(k);
      const Vec2 along(std::cos(heading), std::sin(heading)), across(-std::sin(heading), std::cos(heading));
      for (const auto& [a, b] : {std::pair{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}})
        o.outer.push_back(centre + 0.5 * w * a * along + 0.5 * h * b * across);
      s.obstacles.push_back(std::move(o));
      break;
    }
  }
  return blocks;
}

// The vertical of a 3D layout: the horizontal draws are untouched, so a 3D fleet is its 2D twin
// lifted, and the altitudes come from a stream of their own.
void Lift(const GeneratorSettings& settings, Scenario& s) {
  if (settings.dimensions != 3) return;
  s.dimensions = 3;
  s.altitude = AltitudeBand{0.0, kGeneratedAltitudeBand};
  s.name += "-3d";
  std::mt19937_64 rng(settings.seed ^ 0xd1b54a32d192ed03ULL);
  auto altitude = [&] {
    if (settings.level) return *settings.level;
    return kGeneratedAltitudeClearance + (kGeneratedAltitudeBand - 2.0 * kGeneratedAltitudeClearance) * Uniform01(rng);
  };
  for (UavSpec& u : s.uavs) u.start_z = altitude();
  for (UavSpec& u : s.uavs) u.target_z = altitude();
  // Blocks become buildings from the ground, their heights from a stream of their own.
  std::mt19937_64 heights(settings.seed ^ 0x94d049bb133111ebULL);
  for (Obstacle& o : s.obstacles)
    o.upper = kGeneratedBuildingLow + (kGeneratedBuildingHigh - kGeneratedBuildingLow) * Uniform01(heights);
}

// kRandom's draws in a square of the given side: random-K and dense-K differ only in it.
std::optional<Scenario> RandomIn(const GeneratorSettings& settings, double side, const std::string& layout) {
  const int count = settings.uavs;
  const std::string blocks_name = settings.obstacles > 0 ? "-obstacles-" + std::to_string(settings.obstacles) : "";
  Scenario s = Base(settings, layout + "-" + std::to_string(count) + blocks_name + "-seed-" + std::to_string(settings.seed));
  s.area = Area{Vec2::Zero(), Vec2(side, side)};
  const std::optional<std::vector<Block>> blocks = Blocks(settings, side, s);
  if (!blocks) return std::nullopt;
  auto off_blocks = [&](const Vec2& p) {
    return std::all_of(blocks->begin(), blocks->end(),
                       [&](const Block& b) { return (b.centre - p).norm() >= b.bound + kGeneratedObstacleGap; });
  };
  std::mt19937_64 rng(settings.seed);
  auto draw = [&] {
    const double x = side * Uniform01(rng);
    return Vec2(x, side * Uniform01(rng));
  };
  SpacedSampler starts(count, side), targets(count, side);
  for (int k = 0; k < count; ++k) {
    int draws = 0;
    Vec2 p = draw();
    while (!starts.FarFromAccepted(p) || !off_blocks(p)) {
      if (++draws > kMaxDraws) return std::nullopt;
      p = draw();
    }
    starts.Accept(p);
  }
  for (int k = 0; k < count; ++k) {
    const Vec2& start = starts.Accepted()[static_cast<std::size_t>(k)];
    int draws = 0;
    Vec2 p = draw();
    while ((p - start).norm() < side / 3.0 || !targets.FarFromAccepted(p) || !off_blocks(p)) {
      if (++draws > kMaxDraws) return std::nullopt;
      p = draw();
    }
    targets.Accept(p);
  }
  for (int k = 0; k < count; ++k) {
    s.uavs[static_cast<std::size_t>(k)].start = starts.Accepted()[static_cast<std::size_t>(k)];
    s.uavs[static_cast<std::size_t>(k)].target = targets.Accepted()[static_cast<std::size_t>(k)];
  }
  Lift(settings, s);
  s.max_steps = FittedMaxSteps(s);
  // Routes round blocks are longer than the straight bound FittedMaxSteps allows for.
  if (settings.obstacles > 0) s.max_steps = std::min(2 * s.max_steps, ValidationLimits{}.max_steps);
  return s;
}

std::optional<Scenario> Random(const GeneratorSettings& settings) {
  return RandomIn(settings, RandomSquareSide(settings.uavs), "random");
}

// The crowded layouts' area: their points' bounding box with this margin, m.
constexpr double kCrowdedMargin = 10.0;

void FitCrowded(Scenario& s) {
  Vec2 low = s.uavs.front().start, high = low;
  for (const UavSpec& u : s.uavs) {
    low = low.cwiseMin(u.start).cwiseMin(u.target);
    high = high.cwiseMax(u.start).cwiseMax(u.target);
  }
  s.area = Area{low - Vec2::Constant(kCrowdedMargin), high + Vec2::Constant(kCrowdedMargin)};
  const double steps = kCrowdedStepsPerBound * TimeBoundSteps(s.uavs, s.tau) + kGeneratedExtraSteps;
  s.max_steps = static_cast<int>(std::min(steps, static_cast<double>(ValidationLimits{}.max_steps)));
}

// Two facing rows: U(i) at (6 i, 0) and U(K/2 + i) at (6 i, 100) trade places.
std::optional<Scenario> LineSwap(const GeneratorSettings& settings, std::string& error) {
  if (settings.uavs < 2 || settings.uavs % 2 != 0) {
    error = "uavs must be even for line-swap, two rows of uavs / 2 (got " + std::to_string(settings.uavs) + ")";
    return std::nullopt;
  }
  const int row = settings.uavs / 2;
  Scenario s = Base(settings, "line-swap-" + std::to_string(settings.uavs));
  for (int i = 0; i < row; ++i) {
    const Vec2 south(kLineSwapSpacing * i, 0.0), north(kLineSwapSpacing * i, kLineSwapAcross);
    UavSpec& a = s.uavs[static_cast<std::size_t>(i)];
    UavSpec& b = s.uavs[static_cast<std::size_t>(row + i)];
    a.start = b.target = south;
    a.target = b.start = north;
  }
  FitCrowded(s);
  return s;
}

// n, when count is factor * n^2 for a whole n >= 1; else 0.
int SquareSide(int count, int factor) {
  if (count % factor != 0) return 0;
  const int n = static_cast<int>(std::lround(std::sqrt(static_cast<double>(count / factor))));
  return n >= 1 && n * n * factor == count ? n : 0;
}

// Four n x n blocks north, east, south and west of the origin (in that order, n^2 UAVs each),
// each moved by minus twice its centre: it lands where the opposite block started.
std::optional<Scenario> Crossing(const GeneratorSettings& settings, std::string& error) {
  const int n = SquareSide(settings.uavs, 4);
  if (n < 1 || n > kMaxCrossingBlockSide) {
    error = "uavs must be 4 n^2 with n from 1 to " + std::to_string(kMaxCrossingBlockSide) +
            " for crossing, four n x n blocks (got " + std::to_string(settings.uavs) + ")";
    return std::nullopt;
  }
  Scenario s = Base(settings, "crossing-" + std::to_string(settings.uavs));
  std::size_t k = 0;
  for (int block = 0; block < 4; ++block) {
    const double angle = M_PI / 2.0 - block * M_PI / 2.0;  // N, E, S, W
    const Vec2 centre(std::round(kCrossingReach * std::cos(angle)), std::round(kCrossingReach * std::sin(angle)));
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const Vec2 offset = kCrossingSpacing * Vec2(i - 0.5 * (n - 1), j - 0.5 * (n - 1));
        UavSpec& u = s.uavs[k++];
        u.start = centre + offset;
        u.target = offset - centre;
      }
  }
  FitCrowded(s);
  return s;
}

std::optional<Scenario> Dense(const GeneratorSettings& settings, std::string& error) {
  std::optional<Scenario> s = RandomIn(settings, DenseSquareSide(settings.uavs), "dense");
  if (!s) {
    error = "dense layout: no admissible point after " + std::to_string(kMaxDraws) + " draws";
    return std::nullopt;
  }
  FitCrowded(*s);
  s->area = Area{Vec2::Zero(), Vec2::Constant(DenseSquareSide(settings.uavs))};
  return s;
}

// U(n i + j) starts at (6 i, 6 j) and is sent to the point a seeded shuffle gives it, redrawn
// until no UAV keeps its own (a derangement: about e draws).
std::optional<Scenario> Formation(const GeneratorSettings& settings, std::string& error) {
  const int n = SquareSide(settings.uavs, 1);
  if (n < 2) {
    error = "uavs must be n^2 with n >= 2 for formation, an n x n grid (got " + std::to_string(settings.uavs) + ")";
    return std::nullopt;
  }
  const std::size_t count = static_cast<std::size_t>(settings.uavs);
  std::vector<std::size_t> to(count);
  std::mt19937_64 rng(settings.seed);
  for (int draws = 0;; ++draws) {
    if (draws > kMaxDraws) {
      error = "formation layout: no derangement after " + std::to_string(kMaxDraws) + " draws";
      return std::nullopt;
    }
    for (std::size_t k = 0; k < count; ++k) to[k] = k;
    for (std::size_t k = count - 1; k > 0; --k)
      std::swap(to[k], to[std::min(k, static_cast<std::size_t>(Uniform01(rng) * static_cast<double>(k + 1)))]);
    bool moved = true;
    for (std::size_t k = 0; k < count; ++k) moved = moved && to[k] != k;
    if (moved) break;
  }
  Scenario s = Base(settings, "formation-" + std::to_string(settings.uavs) + "-seed-" + std::to_string(settings.seed));
  auto point = [&](std::size_t k) -> Vec2 {
    return kFormationSpacing * Vec2(static_cast<double>(k / static_cast<std::size_t>(n)),
                                    static_cast<double>(k % static_cast<std::size_t>(n)));
  };
  for (std::size_t k = 0; k < count; ++k) {
    s.uavs[k].start = point(k);
    s.uavs[k].target = point(to[k]);
    s.uavs[k].on_arrival = OnArrival::kHover;
  }
  FitCrowded(s);
  return s;
}

// RVO2's examples/Circle.cc: agent k at 200 (cos 2 pi k / K, sin 2 pi k / K), bound for its antipode.
std::optional<Scenario> RvoCircle(const GeneratorSettings& settings, std::string& error) {
  if (settings.uavs > kMaxRvoCircleUavs) {
    error = "uavs must be between 1 and " + std::to_string(kMaxRvoCircleUavs) + " for rvo-circle (got " +
            std::to_string(settings.uavs) + ")";
    return std::nullopt;
  }
  Scenario s = Base(settings, "rvo-circle-" + std::to_string(settings.uavs));
  s.tau = 0.25;
  for (int k = 0; k < settings.uavs; ++k) {
    const double angle = 2.0 * M_PI * k / settings.uavs;
    UavSpec& u = s.uavs[static_cast<std::size_t>(k)];
    u.start = kRvoCircleRadius * Vec2(std::cos(angle), std::sin(angle));
    u.target = -u.start;
    u.radius = 1.5;
    u.v_max = 2.0;
  }
  FitCrowded(s);
  return s;
}

Scenario Circle(const GeneratorSettings& settings) {
  const int count = settings.uavs;
  const double radius = CircleRadius(count);
  Scenario s = Base(settings, "circle-" + std::to_string(count));
  s.area = Area{Vec2(-radius, -radius), Vec2(radius, radius)};
  for (int k = 0; k < count; ++k) {
    const double angle = 2.0 * M_PI * k / count;
    UavSpec& u = s.uavs[static_cast<std::size_t>(k)];
    u.start = radius * Vec2(std::cos(angle), std::sin(angle));
    u.target = -u.start;
  }
  GeneratorSettings level = settings;
  if (!level.level) level.level = 0.5 * kGeneratedAltitudeBand;
  Lift(level, s);
  s.max_steps = FittedMaxSteps(s);
  return s;
}

// The sphere swap: every straight line passes through the centre, at times spread by the climb
// limit (a polar UAV flies 2 R at v_max_vertical, an equatorial one at v_max).
Scenario Sphere(const GeneratorSettings& settings) {
  const int count = settings.uavs;
  const double radius = settings.radius.value_or(SphereRadius(count));
  Scenario s = Base(settings, "sphere-" + std::to_string(count));
  s.dimensions = 3;
  s.altitude = AltitudeBand{0.0, 2.0 * (radius + kGeneratedAltitudeClearance)};
  s.area = Area{Vec2(-radius, -radius), Vec2(radius, radius)};
  const double centre_z = radius + kGeneratedAltitudeClearance;
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector3d p = radius * FibonacciSpherePoint(k, count);
    UavSpec& u = s.uavs[static_cast<std::size_t>(k)];
    u.start = p.head<2>();
    u.target = -u.start;
    u.start_z = centre_z + p.z();
    u.target_z = centre_z - p.z();
  }
  s.max_steps = FittedMaxSteps(s);
  return s;
}

}  // namespace

const char* AsString(GeneratedLayout layout) {
  switch (layout) {
    case GeneratedLayout::kRandom:
      return "random";
    case GeneratedLayout::kCircle:
      return "circle";
    case GeneratedLayout::kSphere:
      return "sphere";
    case GeneratedLayout::kLineSwap:
      return "line-swap";
    case GeneratedLayout::kCrossing:
      return "crossing";
    case GeneratedLayout::kDense:
      return "dense";
    case GeneratedLayout::kFormation:
      return "formation";
    case GeneratedLayout::kRvoCircle:
      return "rvo-circle";
  }
  return "unknown";
}

double RandomSquareSide(int uavs) { return 20.0 * std::sqrt(static_cast<double>(uavs)); }

double DenseSquareSide(int uavs) { return 10.0 * std::sqrt(static_cast<double>(uavs)); }

int DefaultUavs(GeneratedLayout layout) {
  switch (layout) {
    case GeneratedLayout::kLineSwap:
      return 40;
    case GeneratedLayout::kCrossing:
      return 64;
    case GeneratedLayout::kDense:
      return 256;
    case GeneratedLayout::kFormation:
      return 100;
    case GeneratedLayout::kRvoCircle:
      return 250;
    case GeneratedLayout::kRandom:
    case GeneratedLayout::kCircle:
    case GeneratedLayout::kSphere:
      break;
  }
  return GeneratorSettings{}.uavs;
}

double CircleRadius(int uavs) { return 5.0 * uavs / (2.0 * M_PI) + 20.0; }

double SphereRadius(int uavs) { return 3.5 * std::sqrt(static_cast<double>(uavs)); }

Eigen::Vector3d FibonacciSpherePoint(int index, int uavs) {
  const double golden_angle = M_PI * (3.0 - std::sqrt(5.0));
  const double z = 1.0 - (2.0 * index + 1.0) / uavs;
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  const double angle = golden_angle * index;
  return {r * std::cos(angle), r * std::sin(angle), z};
}

double SphereLeastUnitSpacing(int uavs) {
  std::vector<Eigen::Vector3d> points(static_cast<std::size_t>(std::max(0, uavs)));
  for (int k = 0; k < uavs; ++k) points[static_cast<std::size_t>(k)] = FibonacciSpherePoint(k, uavs);
  double least = 2.0;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t j = i + 1; j < points.size() && points[i].z() - points[j].z() < least; ++j)
      least = std::min(least, (points[i] - points[j]).norm());
  return least;
}

double SphereLeastRadius(int uavs) { return uavs < 2 ? 0.0 : kGeneratedSpacing / SphereLeastUnitSpacing(uavs); }

GeneratedScenario GenerateScenario(const GeneratorSettings& settings) {
  GeneratedScenario out;
  if (settings.uavs < 1 || settings.uavs > kMaxGeneratedUavs) {
    out.error = "uavs must be between 1 and " + std::to_string(kMaxGeneratedUavs) + " (got " +
                std::to_string(settings.uavs) + ")";
    return out;
  }
  if (!(std::isfinite(settings.sigma) && settings.sigma > 0.0)) {
    std::ostringstream text;
    text << "sigma must be a finite number > 0 (got " << settings.sigma << ")";
    out.error = text.str();
    return out;
  }
  if (settings.obstacles < 0 || settings.obstacles > kMaxGeneratedObstacles ||
      (settings.obstacles > 0 && settings.layout != GeneratedLayout::kRandom)) {
    out.error = "obstacles must be between 0 and " + std::to_string(kMaxGeneratedObstacles) +
                ", and only in the random layout (got " + std::to_string(settings.obstacles) + ")";
    return out;
  }
  if (settings.dimensions != 2 && settings.dimensions != 3) {
    out.error = "dims must be 2 or 3 (got " + std::to_string(settings.dimensions) + ")";
    return out;
  }
  const bool crowded = settings.layout != GeneratedLayout::kRandom && settings.layout != GeneratedLayout::kCircle &&
                       settings.layout != GeneratedLayout::kSphere;
  if (crowded && settings.dimensions != 2) {
    out.error = std::string("dims must be 2 in the ") + AsString(settings.layout) + " layout (got " +
                std::to_string(settings.dimensions) + ")";
    return out;
  }
  if (settings.level) {
    const double low = kGeneratedAltitudeClearance, high = kGeneratedAltitudeBand - kGeneratedAltitudeClearance;
    if (settings.dimensions != 3 || !(*settings.level >= low && *settings.level <= high)) {
      std::ostringstream text;
      text << "level must be in [" << low << ", " << high << "] m and needs dims 3 (got " << *settings.level
           << " with dims " << settings.dimensions << ")";
      out.error = text.str();
      return out;
    }
  }
  if (settings.radius && settings.layout != GeneratedLayout::kSphere) {
    out.error = "radius is only for the sphere layout";
    return out;
  }
  if (settings.layout == GeneratedLayout::kSphere) {
    if (settings.dimensions != 3) {
      out.error = "dims must be 3 in the sphere layout (got " + std::to_string(settings.dimensions) + ")";
      return out;
    }
    if (settings.level) {
      out.error = "level is not for the sphere layout: its altitudes are the sphere's";
      return out;
    }
    if (settings.radius) {
      const double least = SphereLeastRadius(settings.uavs);
      if (!(*settings.radius > 0.0 && *settings.radius >= least && *settings.radius <= kMaxSphereRadius)) {
        std::ostringstream text;
        text << "radius must be > 0 and in [" << least << ", " << kMaxSphereRadius << "] m for " << settings.uavs
             << " UAVs, so that neighbours are at least " << kGeneratedSpacing << " m apart (got " << *settings.radius
             << ")";
        out.error = text.str();
        return out;
      }
    }
    out.scenario = Sphere(settings);
    return out;
  }
  switch (settings.layout) {
    case GeneratedLayout::kCircle:
      out.scenario = Circle(settings);
      return out;
    case GeneratedLayout::kLineSwap:
      out.scenario = LineSwap(settings, out.error);
      return out;
    case GeneratedLayout::kCrossing:
      out.scenario = Crossing(settings, out.error);
      return out;
    case GeneratedLayout::kDense:
      out.scenario = Dense(settings, out.error);
      return out;
    case GeneratedLayout::kFormation:
      out.scenario = Formation(settings, out.error);
      return out;
    case GeneratedLayout::kRvoCircle:
      out.scenario = RvoCircle(settings, out.error);
      return out;
    case GeneratedLayout::kRandom:
    case GeneratedLayout::kSphere:  // generated above
      break;
  }
  out.scenario = Random(settings);
  if (!out.scenario) out.error = "random layout: no admissible point after " + std::to_string(kMaxDraws) + " draws";
  return out;
}

}  // namespace ecaso

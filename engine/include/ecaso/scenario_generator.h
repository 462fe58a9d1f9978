// Generated fleets for tests, benchmarks and sweeps: random-K, circle-K, sphere-K and the crowded
// layouts.
// Pure functions: the same options give the same scenario, bit for bit, on every run.
// Units are SI: m, s, m/s.
#pragma once

#include "ecaso/scenario.h"

#include <cstdint>
#include <optional>
#include <string>

namespace ecaso {

enum class GeneratedLayout {
  /// Starts and targets uniform in a square of side 20 sqrt(K) m (constant density: 400 m^2 a
  /// UAV); starts >= 3 m apart, targets >= 3 m apart, each |target - start| >= side / 3.
  kRandom,
  /// K UAVs evenly spaced on a circle of radius 5 K / (2 pi) + 20 m, each bound for its antipode.
  kCircle,
  /// 3D: K UAVs on a Fibonacci lattice on a sphere (radius SphereRadius(K) unless set), each
  /// bound for its antipode, in an airspace of [0, 2 radius + 2 kGeneratedAltitudeClearance] m.
  kSphere,
  /// Two facing rows of K / 2, kLineSwapSpacing apart in a row and kLineSwapAcross across, each
  /// UAV bound for the start of the one facing it.
  kLineSwap,
  /// Four n x n blocks (K = 4 n^2), kCrossingSpacing apart in a block, centred kCrossingReach north,
  /// south, east and west of one centre, each block flying straight across to the opposite one's place.
  kCrossing,
  /// kRandom's rules in a square of side 10 sqrt(K) m: 100 m^2 a UAV, a quarter of kRandom's.
  kDense,
  /// An n x n grid (K = n^2), kFormationSpacing apart, to a random permutation of itself with no
  /// UAV left in place; on_arrival hover, so the formation stays.
  kFormation,
  /// RVO2's Circle demo: K UAVs evenly on a circle of radius kRvoCircleRadius, each bound for its
  /// antipode, radius 1.5 m, v_max 2 m/s, tau 0.25 s (its sigma is the caller's; the CLI's is 0.5 m).
  kRvoCircle,
};
const char* AsString(GeneratedLayout layout);

struct GeneratorSettings {
  GeneratedLayout layout = GeneratedLayout::kRandom;
  int uavs = 8;            ///< K, 1..kMaxGeneratedUavs
  std::uint64_t seed = 1;  ///< random layout and the mission's GPS noise (Scenario::seed)
  double sigma = 1.0;      ///< every UAV's GPS sigma, m (> 0)
  PlannerMethod method = PlannerSettings{}.method;  ///< the scenario default
  /// kRandom only: this many rectangular blocks in the square (6 to 14 m a side, any heading,
  /// at least kGeneratedObstacleGap apart), drawn before the UAVs, whose starts and targets then
  /// keep kGeneratedObstacleGap from every block; 0 to kMaxGeneratedObstacles.
  int obstacles = 0;
  /// 2, or 3: the same horizontal layout bit for bit, each UAV given a start and a target
  /// altitude in an airspace of [0, kGeneratedAltitudeBand] m, drawn uniform in
  /// [kGeneratedAltitudeClearance, band - clearance] from a stream of their own (random), or all
  /// at `level` (circle: `level`, default half the band). In 3D the blocks are buildings from
  /// the ground, heights uniform in [kGeneratedBuildingLow, kGeneratedBuildingHigh] m from a
  /// stream of their own: the taller reach above the ceiling and are routed round, the others
  /// flown over.
  int dimensions = 2;
  /// 3D only: every start and target at this altitude, m, in [clearance, band - clearance].
  std::optional<double> level;
  /// kSphere only: the sphere's radius, m, in [SphereLeastRadius(K), kMaxSphereRadius];
  /// absent: SphereRadius(K).
  std::optional<double> radius;
};

inline constexpr double kGeneratedAltitudeBand = 100.0;      ///< m: the 3D airspace's ceiling (floor 0)
inline constexpr double kGeneratedAltitudeClearance = 10.0;  ///< m: generated altitudes keep this from floor and ceiling
inline constexpr double kGeneratedBuildingLow = 20.0;    ///< m: the lowest generated building in 3D
inline constexpr double kGeneratedBuildingHigh = 140.0;  ///< m: the tallest

inline constexpr int kMaxGeneratedObstacles = 10000;
inline constexpr double kGeneratedObstacleGap = 6.0;  ///< m: the narrowest street between blocks

inline constexpr int kMaxGeneratedUavs = 100000;
inline constexpr double kGeneratedSpacing = 3.0;  ///< least start-start and target-target distance, m
/// A generated fleet's max_steps is this multiple of its time bound (TimeBoundSteps) ...
inline constexpr int kGeneratedStepsPerBound = 2;
/// ... plus this many steps. Generated missions land within 1.3 of their bound (README, "Fleet
/// scale"); the extra steps cover the whole steps that landing order and noise cost a fleet whose
/// bound is a few steps. Under the scenario default, 2000, a random-10000 result's worst case was
/// 8 GB of JSON, and circle-K beyond K = 6,258 could not reach its targets.
inline constexpr int kGeneratedExtraSteps = 20;

inline constexpr double kLineSwapSpacing = 6.0;    ///< m between neighbours in a row
inline constexpr double kLineSwapAcross = 100.0;    ///< m between the rows
inline constexpr double kCrossingSpacing = 6.0;     ///< m between neighbours in a block
inline constexpr double kCrossingReach = 50.0;      ///< m from the centre to each block's centre
inline constexpr int kMaxCrossingBlockSide = 8;     ///< n: larger blocks would touch at the corners
inline constexpr double kFormationSpacing = 6.0;    ///< m between grid neighbours
inline constexpr double kRvoCircleRadius = 200.0;   ///< m
inline constexpr int kMaxRvoCircleUavs = 400;       ///< the chord stays above the 3 m of two bodies
/// Crowded layouts need more than random-K's twice the bound: their max_steps is this multiple
/// of the bound plus kGeneratedExtraSteps.
inline constexpr int kCrowdedStepsPerBound = 3;

/// The fleet size a layout is flown at when none is given: 40 (line-swap), 64 (crossing),
/// 256 (dense), 100 (formation), 250 (rvo-circle); 8 for random and circle.
int DefaultUavs(GeneratedLayout layout);

/// Side of the random-K square, m.
double RandomSquareSide(int uavs);
/// Side of the dense-K square, m.
double DenseSquareSide(int uavs);
/// Radius of the circle-K ring, m.
double CircleRadius(int uavs);

inline constexpr double kMaxSphereRadius = 10000.0;  ///< m: the polar flight's bound stays within max_steps
/// Default radius of the sphere-K layout, 3.5 sqrt(K) m: about 154 m^2 of sphere a UAV, the
/// density of RVO2-3D's Sphere demo (812 UAVs on 100 m). Nearest neighbours on the Fibonacci
/// lattice are then about 10.8 m apart (at least 9.3 m), beyond the 6.96 m lean-proof separation
/// at sigma 1 m and 1.5 m vertical, so no pair starts within its first-fix requirement.
double SphereRadius(int uavs);
/// The i-th of K points of the Fibonacci lattice on the unit sphere: z = 1 - (2i + 1) / K, turned
/// by the golden angle from one to the next.
Eigen::Vector3d FibonacciSpherePoint(int index, int uavs);
/// Least distance between two of the K lattice points on the unit sphere (a scan of the points,
/// which the lattice lists by falling z, within the best distance so far in z).
double SphereLeastUnitSpacing(int uavs);
/// Least radius whose neighbours are kGeneratedSpacing apart, m.
double SphereLeastRadius(int uavs);

struct GeneratedScenario {
  std::optional<Scenario> scenario;  ///< set when `error` is empty
  std::string error;                 ///< names the setting, e.g. "uavs must be between 1 and 100000 (got 0)"
};

/// Random-K uses rejection sampling on a uniform grid, O(K) expected at this density.
/// max_steps fits the fleet (kGeneratedStepsPerBound); the scenario keeps every other default
/// (epsilon 0.01, tau 1 s, radius 0.5 m, v_max 5 m/s).
GeneratedScenario GenerateScenario(const GeneratorSettings& settings);

}  // namespace ecaso

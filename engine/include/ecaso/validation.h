// Field-named validation of a scenario, done once at entry (OSQP style).
#pragma once

#include "ecaso/scenario.h"

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace ecaso {

/// One problem with one input field. `path` uses the JSON spelling, e.g. "uavs[3].sigma".
struct FieldError {
  std::string path;
  std::string message;  ///< full sentence naming the field, e.g. "uavs[3].sigma must be > 0 (got -1)"
};

/// Documented bounds on scenario values (README, "Reliability"; OpenAPI minimum/maximum). Inside
/// them every computation stays finite and a mission's cost is known from max_steps; outside
/// them a value is physically meaningless for a UAV fleet and only degenerates the numerics.
inline constexpr double kMinEpsilon = 1e-12;       ///< the range the chance math is tested over
inline constexpr double kMinTau = 1e-3;            ///< s
inline constexpr double kMaxTau = 3600.0;          ///< s
/// A live session's step_deadline, s (sessions only: missions keep deterministic budgets).
inline constexpr double kMinStepDeadline = 1e-3;
inline constexpr double kMaxStepDeadline = 3600.0;
inline constexpr double kMinSigma = 1e-9;          ///< m: the filter's variances stay normal doubles
inline constexpr double kMaxLength = 1e6;          ///< m: radius, sigma, arrival_tolerance, margin
inline constexpr double kMaxCoordinate = 1e7;      ///< m: |x|, |y| of starts, targets and the area
inline constexpr double kMaxSpeed = 1e3;           ///< m/s: v_max
inline constexpr double kMaxLookAhead = 30.0;       ///< s: planner.look_ahead
inline constexpr double kMaxProcessNoise = 1e6;    ///< (m/s^2)^2
inline constexpr int kMaxPreflightFixes = 3600;     ///< an hour of 1 Hz fixes on the pad
inline constexpr int kMaxRingVertices = 10000;     ///< vertices of one obstacle ring
inline constexpr int kMaxWaypoints = 1000;         ///< per UAV

/// Hard limits that an embedding service may tighten.
struct ValidationLimits {
  int max_uavs = 100000;  ///< the engine scales to 10,000; the HTTP service sets its own
  int max_steps = 100000;
  int max_obstacles = 100000;
  int max_obstacle_vertices = 1000000;  ///< summed over every ring of every obstacle
};

/// Most errors of one kind listed; the rest are counted in one closing error, so a fleet of 5,000
/// with the same mistake in every UAV gets an answer of a few KB. A kind is a path with its array
/// indices dropped (uavs[].sigma for uavs[3].sigma); the overlapping starts are one kind.
inline constexpr int kMaxErrorsPerKind = 20;

/// Collects errors under that cap: Add() each as it comes, then Close() once.
class CappedErrors {
 public:
  explicit CappedErrors(std::vector<FieldError>& errors) : errors_(errors) {}

  /// Lists `error` unless kMaxErrorsPerKind of its kind are listed already; counts it either way.
  void Add(FieldError error);

  /// Appends, for each kind beyond the cap, one error saying how many were not listed. It names
  /// the array the kind is in (its path before the first '['), e.g. "uavs has 4980 more errors
  /// on uavs[].sigma, not listed (at most 20 of each kind are)".
  void Close();

 private:
  struct Kind {
    std::string name;
    long long count = 0;
  };
  std::vector<FieldError>& errors_;
  std::vector<Kind> kinds_;                               // in the order first seen
  std::unordered_map<std::string, std::size_t> index_;  // kind name -> kinds_ index
};

/// What a scenario stands for. kMission: a flight of the simulated world. kSession: a live
/// session's fleet and settings (its create document), which has no world: its UAVs' starts are
/// optional (the first fix initialises each filter, and an absent start is (0, 0)), so the checks
/// that need true starts (start against target, reachability within max_steps, overlapping
/// starts) are not made. Every other check, each UAV's own fields and every shared setting, is
/// the same for both.
enum class ValidationScope { kMission, kSession };

/// Every problem in the scenario, not just the first, at most kMaxErrorsPerKind of each kind.
/// Empty means valid. O(K log K) in the fleet size K, plus O(V log V) in the obstacles' vertices V:
/// each start, target and waypoint is checked against the obstacles through an R-tree.
std::vector<FieldError> Validate(const Scenario& scenario, const ValidationLimits& limits = {});

/// The same, without the errors at paths `already_reported` says the caller has reported (a
/// field that failed to parse): they are dropped before the cap counts them.
std::vector<FieldError> Validate(const Scenario& scenario, const ValidationLimits& limits,
                                 const std::function<bool(const std::string& path)>& already_reported,
                                 ValidationScope scope = ValidationScope::kMission);

/// One UAV's own fields, as Validate checks each of a scenario's: a non-empty id; start and target
/// within +-kMaxCoordinate m; radius in (0, kMaxLength]; sigma in [kMinSigma, kMaxLength]; v_max in
/// (0, kMaxSpeed]; at most kMaxWaypoints waypoints, each position within +-kMaxCoordinate m and
/// tolerance in (0, kMaxLength]. A live session checks its joining UAVs and its new targets with it. `path` is
/// the UAV's JSON path ("uavs[3]", "join[0]"); errors at paths `already_reported` names are left out.
std::vector<FieldError> ValidateUav(const UavSpec& uav, const std::string& path,
                                    const std::function<bool(const std::string& path)>& already_reported = {});
/// A UAV of a live session (a joining one, or one with a new target), checked as Validate checks
/// each UAV of the session's scenario `session` (its settings; its UAVs are not read): ValidateUav,
/// and in 3D its altitudes inside the band, its vertical limits and what 3D does not fly.
std::vector<FieldError> ValidateSessionUav(const UavSpec& uav, const std::string& path, const Scenario& session,
                                           const std::function<bool(const std::string& path)>& already_reported = {});

/// The inputs of one pair's safety distance on their own (POST /v1/safety-distance and
/// ecaso safety-distance), each under the bound a scenario puts on it: epsilon as Validate's,
/// each sigma as a UAV's sigma, d_th = r_a + r_b in (0, kMaxLength]. Inside them
/// ComputeSafetyDistance is finite for both formulas. A value left unset (absent or not a number
/// in the caller's input) is not checked.
struct SafetyDistanceInput {
  std::optional<double> epsilon;
  std::optional<double> sigma_a;  ///< per-axis GPS sigma of the first UAV, m
  std::optional<double> sigma_b;  ///< of the second, m
  std::optional<double> d_th;     ///< m
};

/// How the caller's input spells each field, for the errors' paths and messages.
struct SafetyDistanceFieldNames {
  std::string epsilon = "epsilon";
  std::string sigma_a = "sigma[0]";
  std::string sigma_b = "sigma[1]";
  std::string d_th = "d_th";
};

std::vector<FieldError> ValidateSafetyDistance(const SafetyDistanceInput& input,
                                               const SafetyDistanceFieldNames& names = {});

}  // namespace ecaso

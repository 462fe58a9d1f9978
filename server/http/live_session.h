// A live control session: the fleet's Controller behind JSON requests. One code path for the
// HTTP session API (POST /v1/sessions/{id}/steps) and `ecaso replay`; no sockets here.
//
// Documents (field by field in openapi/openapi.yaml, SessionCreate, StepRequest, StepAnswer,
// SessionPatch, SessionState):
//   create  {"name"?, "epsilon"?, "tau"?, "arrival_tolerance"?, "stall_steps"?, "arrival_priority"?,
//            "planner"?, "filter"?, "obstacle_epsilon"?, "obstacles"?, "frame"?, "zones"?,
//            "uavs": [{"id", "target", "radius"?, "sigma"?, "v_max"?, "start"?, "waypoints"?, "on_arrival"?, "cooperative"?}]}
//   step    {"step": n, "fixes": [{"id": "U1", "position": [x, y], "velocity"?: [vx, vy]}, ...]}
//           (a 3D session, created with `altitude` and 3-coordinate targets: "position": [x, y, z])
//   patch   {"join"?: [uav, ...], "leave"?: ["U1", ...], "targets"?: [{"id", "target"}, ...],
//            "obstacles"?: {"add"?: [obstacle, ...], "remove"?: ["name", ...]},
//            "zones"?: {"add"?: <FeatureCollection or ED-269>, "remove"?: ["zone name", ...]}}
// Units are SI: m, s, m/s. With `frame` every position in and out is [lon, lat] in degrees
// (read and written by the scenario's code, json_codec.h); velocities stay m/s east-north.
#pragma once

#include "ecaso/controller.h"
#include "ecaso/stall_detector.h"
#include "ecaso/validation.h"
#include "json_codec.h"

#include <nlohmann/json.hpp>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ecaso::live {

struct SessionSpec {
  std::string name = "session";
  ControllerSettings settings;
  int stall_steps = 20;  ///< see Scenario::stall_steps: the answers say `deadlock` after as many steps
  std::vector<UavSpec> uavs;
  /// A geodetic session's origin: `uavs` and the obstacles hold local metres of it.
  std::optional<json::GeoFrame> frame;
  /// Per obstacle of settings.obstacles, the zone it came from; empty for an obstacle (or none).
  std::vector<std::string> obstacle_zones;
  /// `pairs: "all"` at create: every answer lists every pair of the plan, not only the close ones.
  bool all_pairs = false;
};

/// The answers' default pair list: the pairs whose planned distance is within this factor of
/// their required distance, the ones whose constraint binds or nearly binds.
inline constexpr double kListedPairFactor = 1.1;

struct SessionSpecParse {
  std::optional<SessionSpec> spec;  ///< set only when `errors` is empty
  std::vector<FieldError> errors;   ///< every problem, each naming its field
};

/// Reads a create document: the scenario reader and Validate, in their session scope, so that a
/// session's settings and UAVs meet the bounds a mission's do.
SessionSpecParse ParseSessionSpec(const nlohmann::json& document, int max_uavs);
/// The same under the service's caps (UAVs, obstacles and their vertices).
SessionSpecParse ParseSessionSpec(const nlohmann::json& document, const ValidationLimits& limits);

/// The create document of a spec: reading it back gives the same controller, bit for bit. It is
/// in the engine's local metres (a geodetic spec's frame and zone names are not written), so a
/// fix log of a geodetic mission replays in metres.
json::Document SessionSpecToJson(const SessionSpec& spec);

/// The session spec of a scenario (its starts are dropped).
SessionSpec SessionSpecOf(const Scenario& scenario);

/// A fix log (`ecaso run --record-fixes`, read by `ecaso replay`) is JSON lines: this header,
/// {"ecaso_fix_log": 1, "session": <create document>}, then one step request body per line
/// (or {"patch": <patch document>}).
inline constexpr int kFixLogVersion = 1;
json::Document FixLogHeader(const SessionSpec& spec);
/// A document as one line of JSON lines: compact, newline-terminated.
std::string JsonLine(const json::Document& document);
/// The step request body of one step; UAVs without a fix (empty entries) are left out.
/// In 3D, `fixes_z` (parallel to `fixes`) gives each fix its altitude: [x, y, z].
json::Document FixLogStep(int step, const std::vector<UavSpec>& uavs, const std::vector<std::optional<Vec2>>& fixes,
                          const std::vector<std::optional<double>>* fixes_z = nullptr);

enum class StepOutcome {
  kAnswered,         ///< a new step was planned
  kReplayed,         ///< the last step resent with the same body: the same answer again
  kOutOfOrder,       ///< a step number neither the next nor the last (HTTP 409)
  kInvalid,          ///< the body has bad fields (HTTP 422)
  kAlreadyAnswered,  ///< the last step resent with a different body (HTTP 409, a problem type of its own)
};
inline constexpr StepOutcome kStepOutcomes[] = {StepOutcome::kAnswered, StepOutcome::kReplayed, StepOutcome::kOutOfOrder,
                                                StepOutcome::kInvalid, StepOutcome::kAlreadyAnswered};
const char* AsString(StepOutcome outcome);

struct StepAnswer {
  StepOutcome outcome = StepOutcome::kAnswered;
  json::Document document;          ///< kAnswered, kReplayed: the step's answer
  std::vector<FieldError> errors;   ///< kOutOfOrder, kInvalid, kAlreadyAnswered
  int next_step = 0;                ///< the step number the session expects next
};

struct PatchAnswer {
  std::vector<FieldError> errors;  ///< empty: applied; otherwise nothing changed
};

/// Not thread-safe: the HTTP store serialises the requests of one session.
class Session {
 public:
  Session(std::string id, const SessionSpec& spec, int max_uavs);

  /// With `recorded` (the record of the step when it was first answered, see last_record), the
  /// step is replayed with the wall clock's facts it had then: the same answer, byte for byte.
  StepAnswer Step(const nlohmann::json& body, const RecordedStep* recorded = nullptr);
  /// The clock's facts of the last step answered: what a store keeps so that Step can rebuild it.
  const RecordedStep& last_record() const { return last_record_; }
  /// All or nothing: every field is checked before anything changes.
  PatchAnswer Patch(const nlohmann::json& body);
  /// id, settings, next step and every UAV's state.
  json::Document State() const;

  const std::string& id() const { return id_; }
  int next_step() const { return controller_.steps_taken(); }
  int uav_count() const { return static_cast<int>(controller_.uavs().size()); }

 private:
  json::Document Answer(const StepReport& report) const;
  /// Obstacles or waypoints: the answers and the state carry their fields.
  bool HasAirspace() const;
  /// Non-cooperative UAVs: the answers carry their tracks.
  bool HasIntruders() const;
  struct Airspace {
    std::vector<Obstacle> obstacles;
    std::vector<std::string> zones;  ///< per obstacle, as SessionSpec::obstacle_zones
  };
  /// The obstacle list a patch's `obstacles` and `zones` ({"add", "remove"} each) give, checked
  /// as a create's would be; nullopt with `errors` appended when it is refused.
  std::optional<Airspace> PatchedAirspace(const nlohmann::json& body, std::vector<FieldError>& errors) const;
  /// A local position as this session writes it: [lon, lat] in a geodetic session.
  json::Document Position(const Vec2& p) const;
  /// A 3D position: the above with its altitude, m.
  json::Document Position(const Vec2& p, double z) const;
  /// The mission's StallDetector, step by step: `deadlock` once stall_steps steps in a row made
  /// no progress. A mission ends there; a session goes on saying so.
  void CountStall(const StepReport& report);
  const char* Status() const;

  std::string id_;
  std::string name_;
  int max_uavs_;
  Controller controller_;
  std::vector<std::optional<Vec2>> fixes_;       // per slot, reused each step
  std::vector<std::optional<Vec2>> velocities_;  // per slot: a non-cooperative UAV's velocity report
  std::vector<std::optional<double>> fixes_z_;   // 3D: per slot, the fix's altitude
  int stall_steps_;
  StallDetector stall_detector_;
  bool three_d_;  // settings().dimensions == 3: positions, velocities and fixes have a third number
  int stalled_steps_ = 0;
  std::optional<json::GeoFrame> frame_;
  std::unique_ptr<json::GeoProjection> projection_;  // set with frame_
  std::vector<std::string> obstacle_zones_;          // per controller obstacle, its zone or ""
  bool all_pairs_;
  std::optional<nlohmann::json> last_body_;
  json::Document last_answer_;
  RecordedStep last_record_;
  // The risk ledger so far (docs/method.md, "Risk ledger"): its sum, each UAV's part by id, and
  // the events over epsilon.
  double risk_total_ = 0.0;
  std::map<std::string, double> uav_risk_;
  int risk_over_epsilon_ = 0;
  int budget_not_kept_ = 0;  // steps over their share of a mission budget
  double budget_overrun_ = 0.0;  // their ledgers beyond their shares
  std::optional<double> budget_remaining_;  // after the last step
  std::optional<double> first_over_epsilon_;
};

}  // namespace ecaso::live

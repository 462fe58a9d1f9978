// The framed protocol between `ecaso serve` and its mission worker processes, over two pipes.
//
// A frame is a 16-byte header (magic "ECW1", the JSON head's length as u32, the payload's length
// as u64, both little-endian as the machine is: parent and worker are the same binary) followed by
// a small JSON head and the payload bytes. The parent writes one MissionJob frame; the worker
// answers with one MissionOutcome frame, then waits for the next job. A worker exits 0 when its
// job pipe reaches end of file.
#pragma once

#include "ecaso/validation.h"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ecaso::worker {

/// Largest head or payload a frame may carry: a corrupt length must not make either side
/// allocate without bound. Result documents are capped far below this by the HTTP service.
inline constexpr std::uint64_t kMaxFramePayloadBytes = std::uint64_t{1} << 31;
inline constexpr std::uint32_t kMaxFrameHeadBytes = 1u << 20;

/// Where the worker finds its pipes (the parent dup2()s them there before exec).
inline constexpr int kJobFd = 3;
inline constexpr int kOutcomeFd = 4;

/// Set in the worker's environment to the spawning server's pid. A process that finds it set is
/// a worker, so it must never start workers itself (that would recurse if the binary was not
/// ecaso). The worker compares it with getppid() to tell whether its parent already died: the
/// orphan's new parent is not always pid 1 (in a container the server itself is pid 1).
inline constexpr const char* kWorkerEnvironmentVariable = "ECASO_MISSION_WORKER";

/// What a worker flies: the scenario text exactly as the client sent it (the parent has already
/// validated it) and how the result is to be represented.
struct MissionJob {
  std::string scenario_text;
  double wall_time_limit_s = 0.0;  ///< checked between steps; the parent enforces it inside a step
  bool want_png = false;           ///< the PNG itself instead of the JSON document
  bool include_image = false;      ///< JSON with image_png_base64
  bool want_gif = false;           ///< the animated GIF instead of the JSON document
  bool want_html = false;          ///< the replay page instead of the JSON document
  bool want_geojson = false;       ///< the GeoJSON FeatureCollection instead of the JSON document
  std::vector<std::pair<std::string, std::string>> query;  ///< render query parameters, re-parsed by the worker
  /// Set for a call to a session worker, which holds one live session for its whole life:
  /// SessionCall's names; the payload is then the request body instead of a scenario.
  std::string session_call;
  std::string session_id;     ///< with "create"
  int session_max_uavs = 0;   ///< with "create": the service's --max-uavs
  /// With "step" when the service rebuilds a session: the step's stored record (step_record.h),
  /// so that it is replayed with the wall clock's facts it was first answered with.
  std::string session_record;
};

/// The calls a session worker answers (session_worker.h). The outcome's body is the session's
/// state after create, state and patch, and the step's answer after a step.
namespace session_call {
inline constexpr const char* kCreate = "create";
inline constexpr const char* kStep = "step";
inline constexpr const char* kPatch = "patch";
inline constexpr const char* kState = "state";
}  // namespace session_call

struct MissionOutcome {
  bool ok = false;
  std::string error;  ///< when !ok: why (for the operator's log, never sent to a client)
  std::string content_type;
  std::string body;   ///< the result bytes, identical to `ecaso run`'s for the JSON form
  std::string mission_status;  ///< AsString(MissionStatus)
  double solver_seconds = 0.0;
  int solves = 0;
  int failures = 0;
  /// Session calls: what the session made of the call (live::AsString(StepOutcome) for a step,
  /// the call's name otherwise), the errors of a refused step or patch, and the step it expects.
  std::string session_outcome;
  std::vector<FieldError> session_errors;
  int session_next_step = 0;
  /// An answered step's record (step_record.h): what the store keeps beside its body.
  std::string session_record;
};

enum class FrameStatus { kOk, kEndOfFile, kBroken };

/// Blocking, EINTR-safe whole-buffer I/O on a pipe.
bool WriteAll(int fd, const void* data, std::size_t size);
/// kEndOfFile only when the stream ended before the first byte.
FrameStatus ReadAll(int fd, void* data, std::size_t size);

std::string EncodeJob(const MissionJob& job);
std::optional<MissionJob> DecodeJob(const std::string& head, std::string payload);
std::string EncodeOutcome(const MissionOutcome& outcome);
std::optional<MissionOutcome> DecodeOutcome(const std::string& head, std::string payload);

/// Reads one frame's head and payload.
FrameStatus ReadFrame(int fd, std::string& head, std::string& payload);

}  // namespace ecaso::worker

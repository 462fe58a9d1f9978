#include "mission_worker_protocol.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstring>
#include <unistd.h>

namespace ecaso::worker {
namespace {

using Json = nlohmann::json;

constexpr char kMagic[4] = {'E', 'C', 'W', '1'};
constexpr std::size_t kFrameHeaderBytes = 16;

std::string Frame(const std::string& head, const std::string& payload) {
  std::string out(kFrameHeaderBytes, '\0');
  const auto head_size = static_cast<std::uint32_t>(head.size());
  const auto payload_size = static_cast<std::uint64_t>(payload.size());
  std::memcpy(out.data(), kMagic, 4);
  std::memcpy(out.data() + 4, &head_size, 4);
  std::memcpy(out.data() + 8, &payload_size, 8);
  out += head;
  out += payload;
  return out;
}

}  // namespace

bool WriteAll(int fd, const void* data, std::size_t size) {
  const char* cursor = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t written = ::write(fd, cursor, size);
    if (written < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    cursor += written;
    size -= static_cast<std::size_t>(written);
  }
  return true;
}

FrameStatus ReadAll(int fd, void* data, std::size_t size) {
  char* cursor = static_cast<char*>(data);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t got = ::read(fd, cursor + done, size - done);
    if (got < 0) {
      if (errno == EINTR) continue;
      return FrameStatus::kBroken;
    }
    if (got == 0) return done == 0 ? FrameStatus::kEndOfFile : FrameStatus::kBroken;
    done += static_cast<std::size_t>(got);
  }
  return FrameStatus::kOk;
}

FrameStatus ReadFrame(int fd, std::string& head, std::string& payload) {
  char header[kFrameHeaderBytes];
  const FrameStatus status = ReadAll(fd, header, sizeof header);
  if (status != FrameStatus::kOk) return status;
  if (std::memcmp(header, kMagic, 4) != 0) return FrameStatus::kBroken;
  std::uint32_t head_size = 0;
  std::uint64_t payload_size = 0;
  std::memcpy(&head_size, header + 4, 4);
  std::memcpy(&payload_size, header + 8, 8);
  if (head_size > kMaxFrameHeadBytes || payload_size > kMaxFramePayloadBytes) return FrameStatus::kBroken;
  head.assign(head_size, '\0');
  payload.assign(static_cast<std::size_t>(payload_size), '\0');
  if (head_size > 0 && ReadAll(fd, head.data(), head.size()) != FrameStatus::kOk) return FrameStatus::kBroken;
  if (payload_size > 0 && ReadAll(fd, payload.data(), payload.size()) != FrameStatus::kOk) return FrameStatus::kBroken;
  return FrameStatus::kOk;
}

std::string EncodeJob(const MissionJob& job) {
  Json query = Json::array();
  for (const auto& [name, value] : job.query) query.push_back({name, value});
  const Json head = {{"wall_time_limit_s", job.wall_time_limit_s},
                     {"want_png", job.want_png},
                     {"include_image", job.include_image},
                     {"want_geojson", job.want_geojson},
                     {"want_gif", job.want_gif},
                     {"want_html", job.want_html},
                     {"query", query},
                     {"session_call", job.session_call},
                     {"session_id", job.session_id},
                     {"session_max_uavs", job.session_max_uavs},
                     {"session_record", job.session_record}};
  // Session ids and bodies are client text: never let invalid UTF-8 throw here.
  return Frame(head.dump(-1, ' ', false, Json::error_handler_t::replace), job.scenario_text);
}

std::optional<MissionJob> DecodeJob(const std::string& head_text, std::string payload) {
  const Json head = Json::parse(head_text, nullptr, false);
  if (!head.is_object()) return std::nullopt;
  try {
    MissionJob job;
    job.scenario_text = std::move(payload);
    job.wall_time_limit_s = head.at("wall_time_limit_s").get<double>();
    job.want_png = head.at("want_png").get<bool>();
    job.include_image = head.at("include_image").get<bool>();
    job.want_geojson = head.at("want_geojson").get<bool>();
    job.want_gif = head.value("want_gif", false);
    job.want_html = head.value("want_html", false);
    for (const auto& pair : head.at("query")) job.query.emplace_back(pair.at(0).get<std::string>(), pair.at(1).get<std::string>());
    job.session_call = head.at("session_call").get<std::string>();
    job.session_id = head.at("session_id").get<std::string>();
    job.session_max_uavs = head.at("session_max_uavs").get<int>();
    job.session_record = head.at("session_record").get<std::string>();
    return job;
  } catch (const Json::exception&) {
    return std::nullopt;
  }
}

std::string EncodeOutcome(const MissionOutcome& outcome) {
  Json errors = Json::array();
  for (const FieldError& error : outcome.session_errors) errors.push_back({error.path, error.message});
  const Json head = {{"ok", outcome.ok},
                     {"error", outcome.error},
                     {"content_type", outcome.content_type},
                     {"mission_status", outcome.mission_status},
                     {"solver_seconds", outcome.solver_seconds},
                     {"solves", outcome.solves},
                     {"failures", outcome.failures},
                     {"session_outcome", outcome.session_outcome},
                     {"session_errors", errors},
                     {"session_next_step", outcome.session_next_step},
                     {"session_record", outcome.session_record}};
  return Frame(head.dump(-1, ' ', false, Json::error_handler_t::replace), outcome.body);
}

std::optional<MissionOutcome> DecodeOutcome(const std::string& head_text, std::string payload) {
  const Json head = Json::parse(head_text, nullptr, false);
  if (!head.is_object()) return std::nullopt;
  try {
    MissionOutcome outcome;
    outcome.body = std::move(payload);
    outcome.ok = head.at("ok").get<bool>();
    outcome.error = head.at("error").get<std::string>();
    outcome.content_type = head.at("content_type").get<std::string>();
    outcome.mission_status = head.at("mission_status").get<std::string>();
    outcome.solver_seconds = head.at("solver_seconds").get<double>();
    outcome.solves = head.at("solves").get<int>();
    outcome.failures = head.at("failures").get<int>();
    outcome.session_outcome = head.at("session_outcome").get<std::string>();
    for (const auto& error : head.at("session_errors"))
      outcome.session_errors.push_back({error.at(0).get<std::string>(), error.at(1).get<std::string>()});
    outcome.session_next_step = head.at("session_next_step").get<int>();
    outcome.session_record = head.at("session_record").get<std::string>();
    return outcome;
  } catch (const Json::exception&) {
    return std::nullopt;
  }
}

}  // namespace ecaso::worker

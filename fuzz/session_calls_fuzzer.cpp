// Sequences of session calls over HTTP, in-process, against real session workers: creates,
// steps, patches, GETs and DELETEs of up to three sessions in any order, each line of the input
// one call ("C<body>" create, "S<n><body>" step, "P<n><body>" patch, "G<n>" get, "D<n>" delete of
// the n-th session created). A 500, or a session worker that dies (503 worker-lost), is a bug:
// every call must get a problem document or an answer, whatever came before it.
#include "http_problem.h"
#include "http_service.h"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace {

ecaso::http::HttpService& Service() {
  static ecaso::http::HttpService* service = [] {
    ecaso::http::ServeConfig config;
    config.port = 0;
    config.threads = 2;
    config.max_uavs = 4;
    config.max_sessions = 3;
    config.max_step_time_limit_s = 0.5;  // a create must ask for step_time_limit <= 0.5
    config.kill_grace_s = 1.0;
    config.max_body_bytes = 1 << 14;
    config.access_log = false;
    config.worker_executable = ECASO_BINARY;
    return new ecaso::http::HttpService(config);
  }();
  return *service;
}

std::string Request(const char* method, const std::string& path, const std::string& body) {
  std::string raw = std::string(method) + " " + path + " HTTP/1.1\r\nHost: fuzz\r\n";
  if (!body.empty())
    raw += "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
  return raw + "\r\n" + body;
}

// The problem type of a response, read from its parsed body: a body may echo a field name that
// the input chose, so a substring search would take an echoed name for the service's own verdict.
std::string ProblemType(const std::string& response) {
  const std::size_t at = response.find("\r\n\r\n");
  if (at == std::string::npos) return {};
  const nlohmann::json body = nlohmann::json::parse(response.substr(at + 4), nullptr, false);
  if (!body.is_object() || !body.contains("type") || !body["type"].is_string()) return {};
  return body["type"].get<std::string>();
}

std::string Location(const std::string& response) {
  const std::size_t at = response.find("\r\nLocation: ");
  if (at == std::string::npos) return {};
  const std::size_t begin = at + 12;
  return response.substr(begin, response.find("\r\n", begin) - begin);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ecaso::http::HttpService& service = Service();
  std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
  std::vector<std::string> sessions;
  std::string line;
  for (int count = 0; count < 16 && std::getline(lines, line); ++count) {
    if (line.empty()) continue;
    const char op = line[0];
    const std::size_t slot = line.size() > 1 ? static_cast<unsigned char>(line[1]) % 3 : 0;
    const std::string body = line.size() > 2 ? line.substr(2) : std::string();
    const std::string target = slot < sessions.size() ? sessions[slot] : "/v1/sessions/none";
    std::string raw;
    switch (op) {
      case 'C': raw = Request("POST", "/v1/sessions", line.substr(1)); break;
      case 'S': raw = Request("POST", target + "/steps", body); break;
      case 'P': raw = Request("PATCH", target, body); break;
      case 'G': raw = Request("GET", target, ""); break;
      case 'D': raw = Request("DELETE", target, ""); break;
      default: continue;
    }
    const std::string response = service.ProcessRawRequest(raw);
    if (response.rfind("HTTP/1.1 500", 0) == 0) __builtin_trap();
    if (ProblemType(response) == ecaso::http::kWorkerLostProblem.type) __builtin_trap();
    if (op == 'C' && response.rfind("HTTP/1.1 201", 0) == 0) sessions.push_back(Location(response));
  }
  // Each input starts from no sessions: the service holds at most three.
  for (const std::string& location : sessions) (void)service.ProcessRawRequest(Request("DELETE", location, ""));
  return 0;
}

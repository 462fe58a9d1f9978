// A whole raw HTTP request, parsed and routed by the service in-process (no socket): request line,
// headers, body, content negotiation, every route and the error handlers. Missions are kept small
// (3 UAVs, 30 steps, 1 s) so a valid one flies within the harness's time limit. A 500 is a bug:
// the service must answer every request with a problem document naming what is wrong.
#include "http_service.h"

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace {

ecaso::http::HttpService& Service() {
  static ecaso::http::HttpService* service = [] {
    ecaso::http::ServeConfig config;
    config.port = 0;
    config.threads = 2;
    config.queue_capacity = 1;
    config.max_uavs = 3;
    config.max_steps = 30;
    config.mission_timeout_s = 1.0;
    config.max_body_bytes = 1 << 16;
    config.access_log = false;
    return new ecaso::http::HttpService(config);
  }();
  return *service;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string response =
      Service().ProcessRawRequest(std::string_view(reinterpret_cast<const char*>(data), size));
  if (response.rfind("HTTP/1.1 500", 0) == 0) __builtin_trap();
  return 0;
}

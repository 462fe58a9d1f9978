// One raw HTTP/1.1 request parsed and routed by cpp-httplib without a socket: the same request
// line and header parsing, body reading, routing, handlers and response writing as a connection
// gets, over a string. For the fuzz harness and tests; the service itself serves sockets through
// the same object, with GuardedServer's connection limits.
#pragma once

#include "http_guarded_server.h"

#include <string>
#include <string_view>

namespace ecaso::http {

class InProcessServer : public GuardedServer {
 public:
  using GuardedServer::GuardedServer;

  /// The response bytes (status line, headers, body) for `raw`, or "" when httplib closed the
  /// connection without an answer.
  std::string ProcessRaw(std::string_view raw);
};

}  // namespace ecaso::http

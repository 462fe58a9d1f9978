// httplib::Server with bounded connections: the protection against slow and idle clients, and
// the byte limits on what one request may make the server read.
//
// cpp-httplib 0.11 (Debian 12) serves each connection on one pool thread for its whole keep-alive
// life, bounds each recv() by its read timeout but not a whole request (a client that sends a
// header byte every few seconds holds a thread for ever), reads a chunked body whole whatever
// set_payload_max_length says, and binds with SO_REUSEPORT (a second server on the same port
// binds too). This class replaces httplib's per-connection loop (process_and_close_socket, a
// virtual that httplib calls for each accepted socket) and its bind:
// - a connection between requests (and before its first) holds no thread: it waits in one epoll
//   set, and goes to a pool thread when its next request's first byte arrives. It is closed after
//   `keep_alive` there. So idle connections, however many, never keep a request from a thread;
// - at `max_connections` open connections a new one sheds the oldest idle connection; only when
//   none is idle is it answered with a canned 503 and closed on the accept thread, without a read;
// - a request's line, headers and body must arrive within `request_timeout` of its first byte
//   (else 408 and the connection closes);
// - a response must be written within `write_timeout` of its first byte;
// - every accepted connection has Nagle off (TCP_NODELAY): httplib writes the headers and the
//   body in two sends, and under Nagle the body would wait for the client's delayed ACK (40 ms)
//   on every request after a kept-open connection's first;
// - headers may take at most `max_header_bytes` (a request line that does not end within them is
//   414), and a body at most `max_body_bytes` plus chunk framing (`BodyBytesAllowed`), whatever its
//   transfer encoding; then the read stops and the request is answered 413;
// - a connection closed with input still unread (an oversized body, a refused request) is closed
//   lingering: half-closed after the response, its input discarded until the client closes or a
//   bound, so that the client reads the answer instead of a reset.
#pragma once

#include "ecaso/scenario.h"  // before httplib.h: its <resolv.h> breaks Eigen's headers
#include "ecaso/validation.h"

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace ecaso::http {

struct ConnectionLimits {
  std::chrono::milliseconds keep_alive{2000};
  std::chrono::milliseconds request_timeout{10000};
  std::chrono::milliseconds write_timeout{10000};
  std::size_t max_header_bytes = 64 * 1024;
  std::size_t max_body_bytes = 1 << 20;
  int max_connections = 1024;
  int threads = 256;
};

/// Raw bytes a body of at most `max_body_bytes` may take on the wire: chunk framing adds a hex
/// size and two CRLFs a chunk, which stays under one eighth for chunks of 64 bytes and more.
std::size_t BodyBytesAllowed(std::size_t max_body_bytes);

/// Longest request line httplib parses (CPPHTTPLIB_REQUEST_URI_MAX_LENGTH); longer is 414.
inline constexpr std::size_t kMaxRequestLineBytes = 8192;

/// True when the peer of `socket` has closed or reset the connection, so that no answer can reach
/// it any more (an HTTP/1.1 client does not half-close while it waits for its response). Never
/// blocks; false for -1.
bool PeerHasHungUp(int socket);

/// A request whose body cannot be delimited safely, or is announced over the limit: its status
/// (400 or 413) and the error naming the header.
struct FramingProblem {
  int status = 400;
  FieldError error;
};
/// Content-Length must be one decimal number (repeated copies must agree) and must not come with
/// Transfer-Encoding (RFC 9112, 6.3: either would let two parsers split the stream differently);
/// a length over `max_body_bytes` is refused before the body is read.
std::optional<FramingProblem> CheckRequestFraming(const httplib::Request& request, std::size_t max_body_bytes);

class GuardedServer : public httplib::Server {
 public:
  explicit GuardedServer(ConnectionLimits limits);
  ~GuardedServer() override;

  /// Call from the pre-routing handler: the headers are in, what follows is the body.
  static void BeginBody();
  /// True when the current request's body (or headers) went past its byte limit.
  static bool CurrentRequestOverLimit();
  /// True when the current request did not arrive within the request timeout.
  static bool CurrentRequestTimedOut();
  /// Closes the connection once `response` is written (and says so in its headers), e.g. after
  /// a refusal that leaves the body unread.
  static void CloseAfterResponse(httplib::Response& response);
  /// The socket of the current request's connection (valid until its handler returns), or -1
  /// outside a connection of this server (the in-process router).
  static int CurrentSocket();

  /// Binds host:port (0 picks a free port) without SO_REUSEPORT, so that a port another server
  /// holds is refused, and listens with room for `backlog` pending connections (httplib's is 5).
  /// Returns the bound port, or -1 with `error` naming the address and the reason.
  int BindAndListen(const std::string& host, int port, int backlog, std::string& error);

  int open_connections() const { return open_connections_.load(); }
  int idle_connections() const { return idle_connections_.load(); }
  std::uint64_t idle_connections_shed() const { return idle_connections_shed_.load(); }
  const ConnectionLimits& limits() const { return limits_; }

 private:
  bool process_and_close_socket(socket_t sock) override;
  /// Serves requests on `sock` while they come back to back, then parks it idle or closes it.
  void Serve(int sock, std::size_t requests_left);
  void CloseConnection(int sock, bool linger, std::chrono::steady_clock::time_point drain_until);

  class ConnectionQueue;
  ConnectionLimits limits_;
  std::atomic<ConnectionQueue*> queue_{nullptr};  ///< while listening
  std::atomic<bool> listened_{false};
  std::atomic<int> open_connections_{0};  ///< accepted and not yet closed: idle, waiting for a thread or served
  std::atomic<int> idle_connections_{0};
  std::atomic<std::uint64_t> idle_connections_shed_{0};
};

}  // namespace ecaso::http

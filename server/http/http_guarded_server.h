// httplib::Server with bounded connections: the protection against slow and idle clients, and
// the byte limits on what one request may make the server read.
//
// cpp-httplib 0.11 (Debian 12) bounds each recv() by its read timeout but not a whole request, so
// a client that sends a header byte every few seconds holds a connection thread for ever; it reads
// a chunked body whole, whatever set_payload_max_length says. This class replaces httplib's
// per-connection loop (process_and_close_socket, a virtual that httplib calls on a pool thread for
// each accepted socket) with one that reads through a DeadlineStream:
// - a connection waits at most `keep_alive` for its next request's first byte (also the first);
// - a request's line, headers and body must arrive within `request_timeout` of its first byte;
// - a response must be written within `write_timeout` of its first byte;
// - headers may take at most `max_header_bytes`, and a body at most `max_body_bytes` plus chunk
//   framing (`BodyBytesAllowed`), whatever its transfer encoding; then the read fails, the
//   connection closes and the request is answered 413 where an answer can still be written.
// Connections beyond `max_connections` (open or waiting for a thread) are answered with a canned
// 503 and closed on the accept thread, without a read.
#pragma once

#include "ecaso/scenario.h"  // before httplib.h: its <resolv.h> breaks Eigen's headers

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <cstddef>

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

/// True when the peer of `socket` has closed or reset the connection, so that no answer can reach
/// it any more (an HTTP/1.1 client does not half-close while it waits for its response). Never
/// blocks; false for -1.
bool PeerHasHungUp(int socket);

class GuardedServer : public httplib::Server {
 public:
  explicit GuardedServer(ConnectionLimits limits);

  /// Call from the pre-routing handler: the headers are in, what follows is the body.
  static void BeginBody();
  /// True when the current request's body (or headers) went past its byte limit.
  static bool CurrentRequestOverLimit();
  /// The socket of the current request's connection (valid until its handler returns), or -1
  /// outside a connection of this server (the in-process router).
  static int CurrentSocket();

  /// httplib 0.11 listens with a backlog of 5, so a burst of connections waits for SYN
  /// retransmits; call after binding to give the kernel's queue room (listen() again only resizes it).
  void WidenListenBacklog(int backlog);

  int open_connections() const { return open_connections_.load(); }
  const ConnectionLimits& limits() const { return limits_; }

 private:
  bool process_and_close_socket(socket_t sock) override;
  bool WaitForRequest(socket_t sock, bool has_buffered_bytes);

  class CountingQueue;
  ConnectionLimits limits_;
  std::atomic<int> open_connections_{0};  ///< accepted and not yet closed, waiting for a thread or not
};

}  // namespace ecaso::http

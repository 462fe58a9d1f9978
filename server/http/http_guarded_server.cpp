#include "http_guarded_server.h"

#include "http_problem.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace ecaso::http {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kReadBufferBytes = 4096;
constexpr int kStopCheckMs = 50;  // how often an idle connection looks for the server's stop

// Written on the accept thread without reading the request, so it is prepared once.
const std::string& TooManyConnectionsResponse() {
  static const std::string response = [] {
    const std::string body = ProblemJson(kTooManyConnectionsProblem, 503,
                                         "the service has its maximum number of open connections; retry after 1 s", {});
    return "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/problem+json\r\nRetry-After: 1\r\n"
           "Connection: close\r\nContent-Length: " +
           std::to_string(body.size()) + "\r\n\r\n" + body;
  }();
  return response;
}

int MillisecondsUntil(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return static_cast<int>(std::clamp<long long>(left, 0, 60 * 60 * 1000));
}

bool PollFor(int sock, short events, Clock::time_point deadline) {
  for (;;) {
    pollfd ready{sock, events, 0};
    const int polled = ::poll(&ready, 1, MillisecondsUntil(deadline));
    if (polled > 0) return true;
    if (polled == 0) return false;
    if (errno != EINTR) return false;
  }
}

void AddressOf(int sock, bool peer, std::string& ip, int& port) {
  sockaddr_storage address{};
  socklen_t length = sizeof address;
  const int got = peer ? ::getpeername(sock, reinterpret_cast<sockaddr*>(&address), &length)
                       : ::getsockname(sock, reinterpret_cast<sockaddr*>(&address), &length);
  if (got != 0) return;
  char text[INET6_ADDRSTRLEN] = {};
  if (address.ss_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(&address);
    ::inet_ntop(AF_INET, &v4->sin_addr, text, sizeof text);
    port = ntohs(v4->sin_port);
  } else if (address.ss_family == AF_INET6) {
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&address);
    ::inet_ntop(AF_INET6, &v6->sin6_addr, text, sizeof text);
    port = ntohs(v6->sin6_port);
  }
  ip = text;
}

// A socket stream whose reads and writes stop at a deadline for the whole request or response,
// not only per recv() and send(), and which stops reading past the request's byte budget.
class DeadlineStream final : public httplib::Stream {
 public:
  DeadlineStream(int sock, const ConnectionLimits& limits) : sock_(sock), limits_(limits) {}

  void BeginRequest() {
    read_deadline_ = Clock::now() + limits_.request_timeout;
    writing_ = false;
    consumed_ = 0;
    body_started_at_ = std::string::npos;
    over_limit_ = false;
  }
  void BeginBody() { body_started_at_ = consumed_; }
  bool over_limit() const { return over_limit_; }
  bool has_buffered_bytes() const { return buffer_begin_ < buffer_end_; }

  bool is_readable() const override { return has_buffered_bytes() || PollFor(sock_, POLLIN, read_deadline_); }
  bool is_writable() const override { return PollFor(sock_, POLLOUT, WriteDeadline()); }

  ssize_t read(char* ptr, std::size_t size) override {
    const std::size_t budget = BytesLeft();
    if (budget == 0) {
      over_limit_ = true;
      return -1;
    }
    size = std::min(size, budget);
    if (!has_buffered_bytes()) {
      if (!PollFor(sock_, POLLIN, read_deadline_)) return -1;
      ssize_t got;
      do {
        got = ::recv(sock_, buffer_, sizeof buffer_, 0);
      } while (got < 0 && errno == EINTR);
      if (got <= 0) return got;
      buffer_begin_ = 0;
      buffer_end_ = static_cast<std::size_t>(got);
    }
    const std::size_t taken = std::min(size, buffer_end_ - buffer_begin_);
    std::memcpy(ptr, buffer_ + buffer_begin_, taken);
    buffer_begin_ += taken;
    consumed_ += taken;
    return static_cast<ssize_t>(taken);
  }

  ssize_t write(const char* ptr, std::size_t size) override {
    if (!writing_) {
      writing_ = true;
      write_deadline_ = Clock::now() + limits_.write_timeout;
    }
    if (!PollFor(sock_, POLLOUT, write_deadline_)) return -1;
    ssize_t sent;
    do {
      sent = ::send(sock_, ptr, size, MSG_NOSIGNAL);
    } while (sent < 0 && errno == EINTR);
    return sent;
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override { AddressOf(sock_, true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { AddressOf(sock_, false, ip, port); }
  socket_t socket() const override { return sock_; }

 private:
  Clock::time_point WriteDeadline() const { return writing_ ? write_deadline_ : Clock::now() + limits_.write_timeout; }
  std::size_t BytesLeft() const {
    if (body_started_at_ == std::string::npos)
      return consumed_ < limits_.max_header_bytes ? limits_.max_header_bytes - consumed_ : 0;
    const std::size_t body_read = consumed_ - body_started_at_;
    const std::size_t allowed = BodyBytesAllowed(limits_.max_body_bytes);
    return body_read < allowed ? allowed - body_read : 0;
  }

  int sock_;
  const ConnectionLimits& limits_;
  char buffer_[kReadBufferBytes];
  std::size_t buffer_begin_ = 0;
  std::size_t buffer_end_ = 0;
  Clock::time_point read_deadline_{};
  Clock::time_point write_deadline_{};
  bool writing_ = false;
  std::size_t consumed_ = 0;                       ///< bytes of this request handed to httplib
  std::size_t body_started_at_ = std::string::npos;  ///< consumed_ when the headers ended
  bool over_limit_ = false;
};

thread_local DeadlineStream* t_stream = nullptr;
// Set on the accept thread while it turns away a connection over the limit.
thread_local bool t_refuse_connection = false;

}  // namespace

// httplib's ThreadPool, counting the connections that wait for a thread or hold one, so the
// accept thread can refuse the ones beyond the limit before they take any memory.
class GuardedServer::CountingQueue final : public httplib::TaskQueue {
 public:
  CountingQueue(GuardedServer& server, std::size_t threads) : server_(server), pool_(threads) {}
  void enqueue(std::function<void()> fn) override {
    if (server_.open_connections_.fetch_add(1) >= server_.limits_.max_connections) {
      t_refuse_connection = true;
      fn();  // answers the canned 503 and closes; decrements the count
      t_refuse_connection = false;
      return;
    }
    pool_.enqueue(std::move(fn));
  }
  void shutdown() override { pool_.shutdown(); }

 private:
  GuardedServer& server_;
  httplib::ThreadPool pool_;
};

std::size_t BodyBytesAllowed(std::size_t max_body_bytes) { return max_body_bytes + max_body_bytes / 8 + 4096; }

GuardedServer::GuardedServer(ConnectionLimits limits) : limits_(limits) {
  new_task_queue = [this] { return new CountingQueue(*this, static_cast<std::size_t>(limits_.threads)); };
  // httplib checks Content-Length against this before reading; chunked bodies are bounded by the stream.
  set_payload_max_length(limits_.max_body_bytes);
}

void GuardedServer::WidenListenBacklog(int backlog) {
  const socket_t sock = svr_sock_;
  if (sock != INVALID_SOCKET) ::listen(sock, backlog);
}

void GuardedServer::BeginBody() {
  if (t_stream) t_stream->BeginBody();
}

bool GuardedServer::CurrentRequestOverLimit() { return t_stream && t_stream->over_limit(); }

int GuardedServer::CurrentSocket() { return t_stream ? t_stream->socket() : -1; }

bool PeerHasHungUp(int socket) {
  if (socket < 0) return false;
  pollfd peer{socket, POLLRDHUP, 0};
  return ::poll(&peer, 1, 0) > 0 && (peer.revents & (POLLRDHUP | POLLHUP | POLLERR)) != 0;
}

bool GuardedServer::WaitForRequest(socket_t sock, bool has_buffered_bytes) {
  if (has_buffered_bytes) return true;
  const auto give_up = Clock::now() + limits_.keep_alive;
  while (svr_sock_ != INVALID_SOCKET) {
    const auto slice = std::min(give_up, Clock::now() + std::chrono::milliseconds(kStopCheckMs));
    if (PollFor(sock, POLLIN, slice)) return true;
    if (Clock::now() >= give_up) return false;
  }
  return false;
}

bool GuardedServer::process_and_close_socket(socket_t sock) {
  bool served = false;
  if (t_refuse_connection) {
    const std::string& refusal = TooManyConnectionsResponse();
    ::send(sock, refusal.data(), refusal.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  } else {
    DeadlineStream stream(sock, limits_);
    t_stream = &stream;
    std::size_t remaining = keep_alive_max_count_;
    while (remaining > 0 && WaitForRequest(sock, stream.has_buffered_bytes())) {
      stream.BeginRequest();
      bool connection_closed = false;
      served = process_request(stream, remaining == 1, connection_closed, nullptr);
      if (!served || connection_closed || stream.over_limit()) break;
      --remaining;
    }
    t_stream = nullptr;
  }
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  open_connections_.fetch_sub(1);
  return served;
}

}  // namespace ecaso::http

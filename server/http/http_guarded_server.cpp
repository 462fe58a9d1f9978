#include "http_guarded_server.h"

#include "http_problem.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <list>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

namespace ecaso::http {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kReadBufferBytes = 4096;
// A lingering close lasts until the request's own deadline (at least kLingerQuiet), ends
// earlier once the client is quiet for kLingerQuiet, and discards at most kMaxLingerBytes.
constexpr auto kLingerQuiet = std::chrono::milliseconds(1000);
constexpr std::size_t kMaxLingerBytes = std::size_t{64} << 20;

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

// httplib answers a request line over kMaxRequestLineBytes with 414 once it has read the whole
// line; one that does not even end within the header budget gets the same answer from here.
const std::string& UriTooLongResponse() {
  static const std::string response = [] {
    const std::string body =
        ProblemJson(414, "the request URI is too long",
                    {{"path", "the request line (method, path and query) may take at most " +
                                  std::to_string(kMaxRequestLineBytes) + " bytes"}});
    return "HTTP/1.1 414 URI Too Long\r\nContent-Type: application/problem+json\r\nConnection: close\r\n"
           "Content-Length: " +
           std::to_string(body.size()) + "\r\n\r\n" + body;
  }();
  return response;
}

// Rounded up, so that a wait that times out has reached its deadline.
int MillisecondsUntil(Clock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return static_cast<int>(std::clamp<long long>(left, 0, 60 * 60 * 1000));
}

// False when the deadline passed (`timed_out` set) or poll failed.
bool PollFor(int sock, short events, Clock::time_point deadline, bool* timed_out = nullptr) {
  for (;;) {
    pollfd ready{sock, events, 0};
    const int polled = ::poll(&ready, 1, MillisecondsUntil(deadline));
    if (polled > 0) return true;
    if (polled == 0) {
      if (timed_out) *timed_out = true;
      return false;
    }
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
    timed_out_ = false;
    read_failed_ = false;
    line_ended_ = false;
    close_requested_ = false;
    written_ = 0;
  }
  void BeginBody() { body_started_at_ = consumed_; }
  void RequestClose() { close_requested_ = true; }
  bool over_limit() const { return over_limit_; }
  bool timed_out() const { return timed_out_; }
  /// The request line did not end within the header budget.
  bool request_line_too_long() const { return over_limit_ && !line_ended_; }
  /// What is left on the connection can no longer be parsed as the next request.
  bool must_close() const { return over_limit_ || read_failed_ || close_requested_; }
  bool wrote_response() const { return written_ > 0; }
  bool has_buffered_bytes() const { return buffer_begin_ < buffer_end_; }
  Clock::time_point read_deadline() const { return read_deadline_; }

  bool is_readable() const override { return has_buffered_bytes() || PollFor(sock_, POLLIN, read_deadline_); }
  bool is_writable() const override { return PollFor(sock_, POLLOUT, WriteDeadline()); }

  ssize_t read(char* ptr, std::size_t size) override {
    const std::size_t budget = BytesLeft();
    if (budget == 0) {
      over_limit_ = true;
      read_failed_ = true;
      return -1;
    }
    size = std::min(size, budget);
    if (!has_buffered_bytes()) {
      ssize_t got = -1;
      for (;;) {
        if (!PollFor(sock_, POLLIN, read_deadline_, &timed_out_)) break;
        got = ::recv(sock_, buffer_, sizeof buffer_, MSG_DONTWAIT);
        if (got >= 0 || (errno != EINTR && errno != EAGAIN)) break;
      }
      if (got <= 0) {
        read_failed_ = true;
        return got;
      }
      buffer_begin_ = 0;
      buffer_end_ = static_cast<std::size_t>(got);
    }
    const std::size_t taken = std::min(size, buffer_end_ - buffer_begin_);
    std::memcpy(ptr, buffer_ + buffer_begin_, taken);
    if (!line_ended_) line_ended_ = std::memchr(ptr, '\n', taken) != nullptr;
    buffer_begin_ += taken;
    consumed_ += taken;
    return static_cast<ssize_t>(taken);
  }

  // Non-blocking sends after poll: one send() of a large body cannot outlast the deadline.
  ssize_t write(const char* ptr, std::size_t size) override {
    if (!writing_) {
      writing_ = true;
      write_deadline_ = Clock::now() + limits_.write_timeout;
    }
    for (;;) {
      if (!PollFor(sock_, POLLOUT, write_deadline_)) return -1;
      const ssize_t sent = ::send(sock_, ptr, size, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (sent >= 0) {
        written_ += static_cast<std::size_t>(sent);
        return sent;
      }
      if (errno != EINTR && errno != EAGAIN) return sent;
    }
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
  bool timed_out_ = false;
  bool read_failed_ = false;  ///< a read ended in an error, a timeout, the end of input or the budget
  bool line_ended_ = false;   ///< the request line's newline has been read
  bool close_requested_ = false;
  std::size_t written_ = 0;  ///< bytes of this request's response sent
};

thread_local DeadlineStream* t_stream = nullptr;

// What process_and_close_socket does with a socket httplib has just accepted: it runs on the
// accept thread (ConnectionQueue::enqueue), parking the socket or refusing it.
enum class AcceptAction { kNone, kPark, kRefuse };
thread_local AcceptAction t_accept_action = AcceptAction::kNone;

bool HasPendingInput(int sock) {
  pollfd ready{sock, POLLIN, 0};
  return ::poll(&ready, 1, 0) > 0 && (ready.revents & POLLIN) != 0;
}

// Half-closes after the response and discards what the client still sends, so that closing with
// unread input does not reset the connection under the response the client has yet to read.
void Linger(int sock, Clock::time_point until) {
  ::shutdown(sock, SHUT_WR);
  char scratch[16384];
  std::size_t drained = 0;
  while (drained < kMaxLingerBytes && PollFor(sock, POLLIN, std::min(until, Clock::now() + kLingerQuiet))) {
    const ssize_t got = ::recv(sock, scratch, sizeof scratch, MSG_DONTWAIT);
    if (got < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (got <= 0) break;
    drained += static_cast<std::size_t>(got);
  }
}

}  // namespace

// httplib's task queue, replaced: the accept thread hands every new connection here. Idle
// connections (before their first request and between requests) wait in one epoll set watched by
// one thread; a connection whose next request starts goes to the pool. The open count includes
// both, so the accept thread can shed an idle connection or refuse a new one before it takes
// any memory.
class GuardedServer::ConnectionQueue final : public httplib::TaskQueue {
 public:
  ConnectionQueue(GuardedServer& server, std::size_t threads) : server_(server), pool_(threads) {
    epoll_ = ::epoll_create1(EPOLL_CLOEXEC);
    wake_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    epoll_event wake{};
    wake.events = EPOLLIN;
    wake.data.u64 = kWakeTag;
    ::epoll_ctl(epoll_, EPOLL_CTL_ADD, wake_, &wake);
    poller_ = std::thread([this] { WatchIdle(); });
  }
  ~ConnectionQueue() override {
    shutdown();
    server_.queue_ = nullptr;
    ::close(epoll_);
    ::close(wake_);
  }

  void enqueue(std::function<void()> fn) override {
    const bool at_limit = server_.open_connections_.fetch_add(1) >= server_.limits_.max_connections;
    t_accept_action = at_limit && !ShedOldestIdle() ? AcceptAction::kRefuse : AcceptAction::kPark;
    fn();  // process_and_close_socket: parks the socket, or answers the canned 503 and closes it
    t_accept_action = AcceptAction::kNone;
  }

  void shutdown() override {
    {
      std::lock_guard lock(mutex_);
      if (stopped_) return;
      stopping_ = true;
    }
    Wake();
    if (poller_.joinable()) poller_.join();
    std::list<Idle> left;
    {
      std::lock_guard lock(mutex_);
      left.swap(idle_);
      by_socket_.clear();
      server_.idle_connections_ -= static_cast<int>(left.size());
    }
    for (const Idle& connection : left) Close(connection);
    // Requests in flight finish; their connections close instead of parking (stopping_).
    pool_.shutdown();
    std::lock_guard lock(mutex_);
    stopped_ = true;
  }

  /// Waits for the next request on `sock`, without a thread, for at most `keep_alive`.
  void Park(int sock, std::size_t requests_left) {
    {
      std::lock_guard lock(mutex_);
      if (!stopping_) {
        const std::uint32_t generation = ++generation_;
        idle_.push_back({sock, generation, requests_left, Clock::now() + server_.limits_.keep_alive});
        epoll_event event{};
        event.events = EPOLLIN | EPOLLRDHUP;
        event.data.u64 = (std::uint64_t{generation} << 32) | static_cast<std::uint32_t>(sock);
        if (::epoll_ctl(epoll_, EPOLL_CTL_ADD, sock, &event) == 0) {
          by_socket_[sock] = std::prev(idle_.end());
          ++server_.idle_connections_;
          // The poller sleeps until the oldest connection's keep-alive ends, or for ever when
          // there was none; every later one ends after it.
          if (idle_.size() == 1) Wake();
          return;
        }
        idle_.pop_back();
      }
    }
    server_.CloseConnection(sock, false, Clock::now());
  }

 private:
  struct Idle {
    int sock;
    std::uint32_t generation;  ///< tells a stale epoll event from one of a reused descriptor
    std::size_t requests_left;
    Clock::time_point close_at;
  };
  static constexpr std::uint64_t kWakeTag = ~std::uint64_t{0};

  void Wake() {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t written = ::write(wake_, &one, sizeof one);
  }

  // Under mutex_.
  void Unpark(std::list<Idle>::iterator connection) {
    ::epoll_ctl(epoll_, EPOLL_CTL_DEL, connection->sock, nullptr);
    by_socket_.erase(connection->sock);
    idle_.erase(connection);
    --server_.idle_connections_;
  }

  void Close(const Idle& connection) { server_.CloseConnection(connection.sock, false, Clock::now()); }

  // An idle connection has no request in flight: closing it costs its client a reconnect, while
  // refusing the new connection would cost an answer.
  bool ShedOldestIdle() {
    Idle oldest{};
    {
      std::lock_guard lock(mutex_);
      if (idle_.empty()) return false;
      oldest = idle_.front();
      Unpark(idle_.begin());
    }
    ++server_.idle_connections_shed_;
    Close(oldest);
    return true;
  }

  void WatchIdle() {
    std::vector<epoll_event> events(256);
    std::vector<Idle> ready, expired;
    for (;;) {
      int timeout_ms = -1;
      {
        std::lock_guard lock(mutex_);
        if (stopping_) return;
        if (!idle_.empty()) timeout_ms = MillisecondsUntil(idle_.front().close_at);
      }
      const int count =
          std::max(0, ::epoll_wait(epoll_, events.data(), static_cast<int>(events.size()), timeout_ms));
      ready.clear();
      expired.clear();
      {
        std::lock_guard lock(mutex_);
        for (int i = 0; i < count; ++i) {
          const std::uint64_t tag = events[static_cast<std::size_t>(i)].data.u64;
          if (tag == kWakeTag) {
            std::uint64_t drained = 0;
            [[maybe_unused]] const ssize_t got = ::read(wake_, &drained, sizeof drained);
            continue;
          }
          const auto found = by_socket_.find(static_cast<int>(tag & 0xffffffffu));
          if (found == by_socket_.end() || found->second->generation != static_cast<std::uint32_t>(tag >> 32))
            continue;
          ready.push_back(*found->second);
          Unpark(found->second);
        }
        const auto now = Clock::now();
        while (!idle_.empty() && idle_.front().close_at <= now) {
          expired.push_back(idle_.front());
          Unpark(idle_.begin());
        }
      }
      for (const Idle& connection : ready) {
        pool_.enqueue([this, connection] { server_.Serve(connection.sock, connection.requests_left); });
      }
      for (const Idle& connection : expired) Close(connection);
    }
  }

  GuardedServer& server_;
  httplib::ThreadPool pool_;
  int epoll_ = -1;
  int wake_ = -1;
  std::mutex mutex_;
  std::list<Idle> idle_;  ///< oldest first: every connection parks with the same keep-alive
  std::unordered_map<int, std::list<Idle>::iterator> by_socket_;
  std::uint32_t generation_ = 0;
  bool stopping_ = false;
  bool stopped_ = false;
  std::thread poller_;
};

std::size_t BodyBytesAllowed(std::size_t max_body_bytes) { return max_body_bytes + max_body_bytes / 8 + 4096; }

std::optional<FramingProblem> CheckRequestFraming(const httplib::Request& request, std::size_t max_body_bytes) {
  const std::size_t copies = request.get_header_value_count("Content-Length");
  if (copies == 0) return std::nullopt;
  if (request.has_header("Transfer-Encoding"))
    return FramingProblem{400, {"Content-Length", "a request must not have both Content-Length and Transfer-Encoding"}};
  std::optional<std::string> length;  // the decimal digits, leading zeros dropped
  for (std::size_t i = 0; i < copies; ++i) {
    const std::string header = request.get_header_value("Content-Length", i);
    std::size_t at = 0;
    for (;;) {
      const std::size_t comma = std::min(header.find(',', at), header.size());
      std::string item = header.substr(at, comma - at);
      item.erase(0, item.find_first_not_of(" \t"));
      item.erase(item.find_last_not_of(" \t") + 1);
      const bool decimal = !item.empty() && std::all_of(item.begin(), item.end(), [](char c) { return c >= '0' && c <= '9'; });
      if (!decimal)
        return FramingProblem{400, {"Content-Length", "Content-Length must be a decimal number of bytes (got \"" +
                                                          header.substr(0, 60) + "\")"}};
      item.erase(0, std::min(item.find_first_not_of('0'), item.size() - 1));
      if (length && *length != item)
        return FramingProblem{400, {"Content-Length", "the request has conflicting Content-Length values (" + *length +
                                                          " and " + item + ")"}};
      length = item;
      if (comma == header.size()) break;
      at = comma + 1;
    }
  }
  const std::string limit = std::to_string(max_body_bytes);
  const bool over = length->size() > limit.size() || (length->size() == limit.size() && *length > limit);
  if (over) return FramingProblem{413, {"", "the body is " + *length + " bytes; the limit is " + limit}};
  return std::nullopt;
}

GuardedServer::GuardedServer(ConnectionLimits limits) : limits_(limits) {
  new_task_queue = [this] {
    listened_ = true;
    auto* queue = new ConnectionQueue(*this, static_cast<std::size_t>(limits_.threads));
    queue_ = queue;
    return queue;
  };
  // httplib checks Content-Length against this before reading; chunked bodies are bounded by the stream.
  set_payload_max_length(limits_.max_body_bytes);
  // httplib's default adds SO_REUSEPORT, with which a second server binds a port already served.
  set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
}

GuardedServer::~GuardedServer() {
  // Bound but never served: httplib closes the listening socket only when it stops listening.
  if (listened_) return;
  const socket_t sock = svr_sock_.exchange(INVALID_SOCKET);
  if (sock != INVALID_SOCKET) ::close(sock);
}

int GuardedServer::BindAndListen(const std::string& host, int port, int backlog, std::string& error) {
  const std::string where = host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  if (const int failed = ::getaddrinfo(host.c_str(), service.c_str(), &hints, &found); failed != 0) {
    error = "cannot listen on " + where + ": " + ::gai_strerror(failed);
    return -1;
  }
  error.clear();
  int bound = -1;
  for (const addrinfo* candidate = found; candidate != nullptr && bound < 0; candidate = candidate->ai_next) {
    const int sock = ::socket(candidate->ai_family, candidate->ai_socktype | SOCK_CLOEXEC, candidate->ai_protocol);
    if (sock < 0) {
      if (error.empty()) error = "cannot listen on " + where + ": " + std::strerror(errno);
      continue;
    }
    int yes = 1;
    int no = 0;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);  // not SO_REUSEPORT
    if (candidate->ai_family == AF_INET6) ::setsockopt(sock, IPPROTO_IPV6, IPV6_V6ONLY, &no, sizeof no);
    if (::bind(sock, candidate->ai_addr, candidate->ai_addrlen) != 0 || ::listen(sock, backlog) != 0) {
      if (error.empty()) error = "cannot listen on " + where + ": " + std::strerror(errno);
      ::close(sock);
      continue;
    }
    bound = sock;
  }
  ::freeaddrinfo(found);
  if (bound < 0) {
    if (error.empty()) error = "cannot listen on " + where + ": no address";
    return -1;
  }
  sockaddr_storage address{};
  socklen_t length = sizeof address;
  int bound_port = -1;
  if (::getsockname(bound, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    if (address.ss_family == AF_INET) bound_port = ntohs(reinterpret_cast<const sockaddr_in*>(&address)->sin_port);
    if (address.ss_family == AF_INET6) bound_port = ntohs(reinterpret_cast<const sockaddr_in6*>(&address)->sin6_port);
  }
  if (bound_port <= 0) {
    error = "cannot listen on " + where + ": " + std::strerror(errno);
    ::close(bound);
    return -1;
  }
  const socket_t previous = svr_sock_.exchange(bound);
  if (previous != INVALID_SOCKET) ::close(previous);
  error.clear();
  return bound_port;
}

void GuardedServer::BeginBody() {
  if (t_stream) t_stream->BeginBody();
}

bool GuardedServer::CurrentRequestOverLimit() { return t_stream && t_stream->over_limit(); }

bool GuardedServer::CurrentRequestTimedOut() { return t_stream && t_stream->timed_out(); }

void GuardedServer::CloseAfterResponse(httplib::Response& response) {
  response.set_header("Connection", "close");
  if (t_stream) t_stream->RequestClose();
}

int GuardedServer::CurrentSocket() { return t_stream ? t_stream->socket() : -1; }

bool PeerHasHungUp(int socket) {
  if (socket < 0) return false;
  pollfd peer{socket, POLLRDHUP, 0};
  return ::poll(&peer, 1, 0) > 0 && (peer.revents & (POLLRDHUP | POLLHUP | POLLERR)) != 0;
}

bool GuardedServer::process_and_close_socket(socket_t sock) {
  ConnectionQueue* const queue = queue_.load();
  if (t_accept_action == AcceptAction::kPark && queue != nullptr) {
    // httplib writes a response's headers and its body in two sends. Under Nagle the body waits
    // for the ACK of the headers, which the client delays (40 ms on Linux) on a kept-open connection.
    const int yes = 1;
    ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
    queue->Park(sock, keep_alive_max_count_);
    return true;
  }
  const std::string& refusal = TooManyConnectionsResponse();
  ::send(sock, refusal.data(), refusal.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  CloseConnection(sock, false, Clock::now());
  return false;
}

void GuardedServer::Serve(int sock, std::size_t requests_left) {
  DeadlineStream stream(sock, limits_);
  t_stream = &stream;
  bool park = false;
  for (;;) {
    stream.BeginRequest();
    bool connection_closed = false;
    const bool served = process_request(stream, requests_left == 1, connection_closed, nullptr);
    if (!stream.wrote_response() && stream.request_line_too_long()) {
      const std::string& refusal = UriTooLongResponse();
      for (std::size_t sent = 0; sent < refusal.size();) {
        const ssize_t n = stream.write(refusal.data() + sent, refusal.size() - sent);
        if (n <= 0) break;
        sent += static_cast<std::size_t>(n);
      }
    }
    if (!served || connection_closed || stream.must_close() || --requests_left == 0 || svr_sock_ == INVALID_SOCKET)
      break;
    if (!stream.has_buffered_bytes()) {
      park = true;
      break;
    }
  }
  t_stream = nullptr;
  ConnectionQueue* const queue = queue_.load();
  if (park && queue != nullptr) {
    queue->Park(sock, requests_left);
    return;
  }
  const bool linger = stream.wrote_response() && (stream.must_close() || HasPendingInput(sock));
  CloseConnection(sock, linger, std::max(stream.read_deadline(), Clock::now() + kLingerQuiet));
}

void GuardedServer::CloseConnection(int sock, bool linger, Clock::time_point drain_until) {
  if (linger) Linger(sock, drain_until);
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  open_connections_.fetch_sub(1);
}

}  // namespace ecaso::http

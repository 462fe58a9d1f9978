#include "http_in_process.h"

#include <algorithm>
#include <cstring>

namespace ecaso::http {
namespace {

// Reads the request from one string and collects the response in another.
class StringStream : public httplib::Stream {
 public:
  explicit StringStream(std::string_view input) : input_(input) {}

  bool is_readable() const override { return position_ < input_.size(); }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t count = std::min(size, input_.size() - position_);
    std::memcpy(ptr, input_.data() + position_, count);
    position_ += count;
    return static_cast<ssize_t>(count);
  }
  ssize_t write(const char* ptr, size_t size) override {
    output_.append(ptr, size);
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 0;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 0;
  }
  socket_t socket() const override { return INVALID_SOCKET; }

  std::string& output() { return output_; }

 private:
  std::string_view input_;
  std::size_t position_ = 0;
  std::string output_;
};

}  // namespace

std::string InProcessServer::ProcessRaw(std::string_view raw) {
  StringStream stream(raw);
  bool connection_closed = false;
  process_request(stream, /*close_connection=*/true, connection_closed, nullptr);
  return std::move(stream.output());
}

}  // namespace ecaso::http

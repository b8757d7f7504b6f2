// Client: a blocking connection to omninavd's command socket (used by the omninav CLI, the
// benchmarks and the tests).
//
// Call() sends one request line and waits (poll with a timeout, never a sleep) for the reply line
// with the same id; lines without a matching id (e.g. a shutting_down notice) are returned too,
// because they end the conversation.
//
// Thread-safety: one thread per Client.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "drivers/base/status.h"
#include "drivers/base/time.h"
#include "drivers/base/unique_fd.h"

namespace omninav {

class Client {
 public:
  static Result<Client> Connect(const std::string& socket_path);

  // Sends raw bytes (a test may send malformed lines).
  Status SendRaw(std::string_view bytes);
  // Reads one line (without the newline). ETIMEDOUT, or EPIPE when the daemon closed.
  Result<std::string> ReadLine(Duration timeout);

  // Sends {"id": n, "cmd": ..., fields...} and returns the parsed reply.
  Result<nlohmann::json> Call(const std::string& cmd,
                              nlohmann::json fields = nlohmann::json::object(),
                              Duration timeout = std::chrono::seconds(10));

  int fd() const { return fd_.get(); }

 private:
  explicit Client(UniqueFd fd) : fd_(std::move(fd)) {}
  UniqueFd fd_;
  std::string buffer_;
  int64_t next_id_ = 1;
};

// The socket the CLI talks to when --socket is not given: $OMNINAV_SOCKET, else
// /run/omninav/omninavd.sock (the systemd unit's RuntimeDirectory).
std::string DefaultClientSocketPath();

}  // namespace omninav

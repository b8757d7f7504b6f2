// CommandServer: the JSON-lines command socket, one epoll loop on its own thread.
//
// Many clients at once; each connection is checked against the PeerPolicy when accepted (a
// refused peer gets one permission_denied line and is closed). Lines longer than
// max_request_bytes are discarded up to their newline and answered with too_large; malformed or
// unknown requests are answered with an error and the connection stays usable. Replies are queued
// per client and written as the socket drains; a client that stops reading while its queue grows
// past max_pending_reply_bytes is dropped (a stuck CLI must not grow the daemon's memory).
//
// The server never touches navigation state. It hands parsed requests to a RequestHandler (on
// the server thread), which answers at once (status) or later, after the control thread replied
// through a lock-free queue: the handler's producer calls Wake() and the server calls OnWake().
//
// Thread-safety: Run() and Send() on the server thread only; Wake() and Stop() from any thread
// (they write an eventfd: no lock, no allocation).
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include "daemon/server/listen_socket.h"
#include "daemon/server/protocol.h"
#include "drivers/base/status.h"
#include "drivers/base/unique_fd.h"

namespace omninav {

using ClientId = uint64_t;  // never reused within a process, so late replies cannot misroute

class CommandServer;

class RequestHandler {
 public:
  virtual ~RequestHandler() = default;
  // A well-formed request from an allowed peer. Answer with server.Send(client, ...) now or later.
  virtual void OnRequest(CommandServer& server, ClientId client, const PeerCredentials& peer,
                         protocol::Request request) = 0;
  // Someone called Wake(): drain reply queues and Send() what is ready.
  virtual void OnWake(CommandServer& server) { (void)server; }
  virtual void OnDisconnect(ClientId client) { (void)client; }
};

class CommandServer {
 public:
  struct Options {
    size_t max_request_bytes = 64 * 1024;
    size_t max_pending_reply_bytes = 16 * 1024 * 1024;
    int max_clients = 64;
    PeerPolicy policy;
  };

  static Result<std::unique_ptr<CommandServer>> Create(UniqueFd listen_fd, Options options,
                                                       RequestHandler* handler);
  ~CommandServer();

  // Serves until Stop(). Returns an error only if epoll itself fails.
  Status Run();
  void Stop();
  void Wake();

  // Queues one reply line (a newline is appended). False if the client is gone.
  bool Send(ClientId client, std::string_view line);
  size_t client_count() const { return clients_.size(); }

  // Counters for status and tests.
  struct Stats {
    uint64_t accepted = 0, refused = 0, requests = 0, errors = 0, dropped_slow = 0;
  };
  const Stats& stats() const { return stats_; }

 private:
  struct Client;
  CommandServer(UniqueFd listen_fd, UniqueFd epoll_fd, UniqueFd wake_fd, Options options,
                RequestHandler* handler);
  void Accept();
  void ReadFrom(Client& c);
  void HandleLine(Client& c, std::string_view line);
  bool RejectTooLarge(ClientId id);  // false: the client was closed
  bool Flush(Client& c);             // false: the client was closed
  void Close(ClientId id);
  void UpdateInterest(Client& c);

  UniqueFd listen_fd_, epoll_fd_, wake_fd_;
  Options options_;
  RequestHandler* handler_;
  std::map<ClientId, std::unique_ptr<Client>> clients_;
  ClientId next_id_ = 1;
  std::atomic<bool> stopping_{false};
  Stats stats_;
};

}  // namespace omninav

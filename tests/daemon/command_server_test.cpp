#include "daemon/server/command_server.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <atomic>
#include <deque>
#include <thread>

#include "daemon/cli/client.h"
#include "daemon/runtime/spsc_queue.h"

namespace omninav {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

// Answers ping at once; "stop" is deferred through a lock-free queue and a Wake() from another
// thread, like the daemon's control-thread replies.
class TestHandler : public RequestHandler {
 public:
  void OnRequest(CommandServer& server, ClientId client, const PeerCredentials& peer,
                 protocol::Request r) override {
    last_uid = peer.uid;
    if (r.command == protocol::Command::kStop) {
      pending.push_back({client, r.id});
      std::thread([this, &server] {
        replies.enqueue(1);
        server.Wake();
      }).detach();
      return;
    }
    server.Send(client, protocol::FormatOk(r.id, {{"cmd", protocol::CommandName(r.command)}}));
  }
  void OnWake(CommandServer& server) override {
    int v;
    while (replies.try_dequeue(v)) {
      auto [client, id] = pending.front();
      pending.pop_front();
      server.Send(client, protocol::FormatOk(id, {{"deferred", true}}));
    }
  }
  void OnDisconnect(ClientId) override { disconnects.fetch_add(1); }

  std::deque<std::pair<ClientId, json>> pending;
  moodycamel::ReaderWriterQueue<int> replies{16};
  std::atomic<int> disconnects{0};
  uid_t last_uid = 12345;
};

class CommandServerTest : public ::testing::Test {
 protected:
  void Start(CommandServer::Options opts = {}) {
    char tmpl[] = "/tmp/omninav-server-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    path_ = dir_ + "/s.sock";
    auto ls = BindListenSocket(path_, 0660);
    ASSERT_TRUE(ls.ok()) << ls.status().message();
    opts.max_request_bytes = 1024;
    auto s = CommandServer::Create(std::move(ls->fd), opts, &handler_);
    ASSERT_TRUE(s.ok()) << s.status().message();
    server_ = std::move(*s);
    thread_ = std::thread([this] { ASSERT_TRUE(server_->Run().ok()); });
  }
  void TearDown() override {
    if (server_) {
      server_->Stop();
      thread_.join();
    }
    ::unlink(path_.c_str());
    ::rmdir(dir_.c_str());
  }
  Client Connect() {
    auto c = Client::Connect(path_);
    EXPECT_TRUE(c.ok()) << c.status().message();
    return std::move(*c);
  }

  TestHandler handler_;
  std::unique_ptr<CommandServer> server_;
  std::thread thread_;
  std::string dir_, path_;
};

TEST_F(CommandServerTest, SocketHasMode0660) {
  Start();
  struct stat st {};
  ASSERT_EQ(::stat(path_.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0660u);
}

TEST_F(CommandServerTest, GoodRequestGetsReplyWithItsId) {
  Start();
  Client c = Connect();
  auto r = c.Call("ping");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ((*r)["ok"], true);
  EXPECT_EQ((*r)["result"]["cmd"], "ping");
  EXPECT_EQ(handler_.last_uid, ::geteuid());  // SO_PEERCRED reached the handler
}

TEST_F(CommandServerTest, BadLinesGetErrorsAndTheConnectionStaysUsable) {
  Start();
  Client c = Connect();
  const char* bad[] = {"garbage", "[]", "{\"cmd\":\"fly\",\"id\":4}", "{\"cmd\":\"goto\"}",
                       "{\"cmd\":\"status\",\"extra\":1}"};
  const char* codes[] = {"bad_json", "bad_request", "unknown_command", "bad_argument",
                         "bad_argument"};
  for (size_t i = 0; i < std::size(bad); ++i) {
    ASSERT_TRUE(c.SendRaw(std::string(bad[i]) + "\n").ok());
    auto line = c.ReadLine(std::chrono::seconds(5));
    ASSERT_TRUE(line.ok()) << line.status().message();
    auto j = json::parse(*line);
    EXPECT_EQ(j["ok"], false);
    EXPECT_EQ(j["error"]["code"], codes[i]) << bad[i];
  }
  auto r = c.Call("ping");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)["ok"], true);
  EXPECT_EQ(server_->stats().errors, 5u);
}

TEST_F(CommandServerTest, OversizedLineIsDiscardedUpToItsNewline) {
  Start();
  Client c = Connect();
  // 5000 bytes of one line, sent in pieces, then a good request on the same connection.
  std::string big = "{\"cmd\":\"node_add\",\"name\":\"" + std::string(5000, 'x') + "\"}\n";
  ASSERT_TRUE(c.SendRaw(big).ok());
  auto line = c.ReadLine(std::chrono::seconds(5));
  ASSERT_TRUE(line.ok());
  EXPECT_EQ(json::parse(*line)["error"]["code"], "too_large");
  auto r = c.Call("ping");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)["ok"], true);
}

TEST_F(CommandServerTest, SplitAndPipelinedRequests) {
  Start();
  Client c = Connect();
  ASSERT_TRUE(c.SendRaw("{\"id\":1,\"cmd\":").ok());
  ASSERT_TRUE(c.SendRaw("\"ping\"}\r\n\n{\"id\":2,\"cmd\":\"nodes\"}\n").ok());
  auto a = c.ReadLine(std::chrono::seconds(5));
  auto b = c.ReadLine(std::chrono::seconds(5));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(json::parse(*a)["id"], 1);
  EXPECT_EQ(json::parse(*b)["id"], 2);
}

TEST_F(CommandServerTest, DeferredRepliesArriveThroughWake) {
  Start();
  Client c = Connect();
  auto r = c.Call("stop");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ((*r)["result"]["deferred"], true);
}

TEST_F(CommandServerTest, ManyClientsAtOnce) {
  Start();
  std::vector<Client> clients;
  for (int i = 0; i < 20; ++i) clients.push_back(Connect());
  for (int round = 0; round < 3; ++round)
    for (auto& c : clients) {
      auto r = c.Call("ping");
      ASSERT_TRUE(r.ok());
      EXPECT_EQ((*r)["ok"], true);
    }
  EXPECT_EQ(server_->stats().accepted, 20u);
}

TEST_F(CommandServerTest, TooManyClientsAreRefusedWithBusy) {
  CommandServer::Options o;
  o.max_clients = 2;
  Start(o);
  Client a = Connect(), b = Connect();
  ASSERT_TRUE(a.Call("ping").ok());
  ASSERT_TRUE(b.Call("ping").ok());
  Client c = Connect();
  auto line = c.ReadLine(std::chrono::seconds(5));
  ASSERT_TRUE(line.ok());
  EXPECT_EQ(json::parse(*line)["error"]["code"], "busy");
}

TEST_F(CommandServerTest, PeerOutsideThePolicyIsRefused) {
  CommandServer::Options o;
  // A policy that admits only some other user and group, not even root: we are refused.
  o.policy = PeerPolicy(::geteuid() + 1, ::getegid() + 1, {}, {}, /*allow_root=*/false);
  Start(o);
  Client c = Connect();
  auto line = c.ReadLine(std::chrono::seconds(5));
  ASSERT_TRUE(line.ok()) << line.status().message();
  auto j = json::parse(*line);
  EXPECT_EQ(j["error"]["code"], "permission_denied");
  EXPECT_FALSE(c.ReadLine(std::chrono::seconds(5)).ok());  // and closed
  EXPECT_EQ(server_->stats().refused, 1u);
}

TEST_F(CommandServerTest, DisconnectIsReported) {
  Start();
  {
    Client c = Connect();
    ASSERT_TRUE(c.Call("ping").ok());
  }
  // After the client closed, a new client's round trip proves the server processed the EOF
  // (it handles events in order on one thread).
  Client d = Connect();
  ASSERT_TRUE(d.Call("ping").ok());
  EXPECT_EQ(handler_.disconnects.load(), 1);
}

TEST_F(CommandServerTest, SecondBindOnALiveSocketIsRefused) {
  Start();
  auto again = BindListenSocket(path_, 0660);
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.status().code(), EADDRINUSE);
}

TEST(PeerPolicyTest, Rules) {
  PeerPolicy p(1000, 1000, {2000}, {3000});
  auto peer = [](uid_t u, gid_t g, std::vector<gid_t> groups = {}) {
    PeerCredentials c;
    c.uid = u;
    c.gid = g;
    c.groups = std::move(groups);
    return c;
  };
  EXPECT_TRUE(p.Allows(peer(0, 0)));
  EXPECT_TRUE(p.Allows(peer(1000, 5)));
  EXPECT_TRUE(p.Allows(peer(5, 1000)));  // the daemon's group (socket mode 0660)
  EXPECT_TRUE(p.Allows(peer(2000, 5)));
  EXPECT_TRUE(p.Allows(peer(5, 3000)));
  EXPECT_TRUE(p.Allows(peer(5, 5, {7, 3000})));  // supplementary group
  EXPECT_FALSE(p.Allows(peer(5, 5, {7})));
  EXPECT_FALSE(PeerPolicy(1000, 1000, {}, {}, false).Allows(peer(0, 0)));
}

}  // namespace
}  // namespace omninav

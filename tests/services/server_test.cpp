// The server against an in-test producer: decimation, per-client queues,
// dropped counts, stalled watchers, refusals and bad requests, with the
// pairs pushed by the test so every count is exact.
#include "omegad/server.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>

#include <filesystem>
#include <thread>

#include "line_client.hpp"
#include "omegad/listen_socket.hpp"

namespace omega::service {
namespace {

using nlohmann::json;
using test::LineClient;

class ServerTest : public ::testing::Test {
 protected:
  void start(ServerOptions options) {
    dir_ = std::filesystem::temp_directory_path() /
           ("omegad-server-test-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "s.sock").string();
    socket_.emplace(ListenSocket::create(path_, 0600, ""));
    options.release = "test";
    auto logger =
        std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
    server_ = std::make_unique<Server>(
        options, *publisher_,
        [] {
          nlohmann::ordered_json status;
          status["daemon"] = "in-test";
          return status;
        },
        logger);
    server_->listen_on(socket_->release_fd());
    thread_ = std::thread([this] { server_->run(); });
  }

  void TearDown() override {
    if (server_) {
      server_->stop();
      thread_.join();
    }
    server_.reset();
    socket_.reset();
    std::filesystem::remove_all(dir_);
  }

  /// Publishes n pairs with consecutive seq numbers, 1 ms apart.
  void publish(std::uint64_t n) {
    for (std::uint64_t i = 0; i < n; ++i) {
      PublishedSample s;
      s.seq = next_seq_;
      s.t_mono_ns = static_cast<MonoNs>(next_seq_) * 1'000'000;
      s.omega = 0.001 * static_cast<double>(next_seq_);
      s.sigma = 0.01;
      ++next_seq_;
      publisher_->push(s);
    }
  }

  /// Connects and consumes the VERSION greeting.
  LineClient connect() {
    LineClient client(path_);
    EXPECT_TRUE(client.connected());
    const json version = client.read_json();
    EXPECT_EQ(version.value("class", ""), "VERSION");
    return client;
  }

  /// Waits until the server has drained everything published (it polls the
  /// publisher every 2 ms), by a round trip after a pause.
  void settle(LineClient& client) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_FALSE(client.request(R"({"cmd":"version"})", "VERSION").is_null());
  }

  std::unique_ptr<Publisher> publisher_ = std::make_unique<Publisher>();
  std::filesystem::path dir_;
  std::string path_;
  std::optional<ListenSocket> socket_;
  std::unique_ptr<Server> server_;
  std::thread thread_;
  std::uint64_t next_seq_ = 1;
};

TEST_F(ServerTest, GreetsWithVersionAndAnswersGetAndStatus) {
  start({});
  LineClient client(path_);
  const json version = client.read_json();
  EXPECT_EQ(version["class"], "VERSION");
  EXPECT_EQ(version["proto"], kProtocolVersion);
  EXPECT_EQ(client.request(R"({"cmd":"get"})", "ERROR")["message"],
            "no estimate yet: the sensors are still starting; retry in a moment");
  publish(3);
  const json omega = client.request(R"({"cmd":"get"})", "OMEGA");
  EXPECT_EQ(omega["seq"], 3);
  EXPECT_DOUBLE_EQ(omega["omega"].get<double>(), 0.003);
  const json status = client.request(R"({"cmd":"status"})", "STATUS");
  EXPECT_EQ(status["daemon"], "in-test");
  EXPECT_EQ(status["clients"]["connected"], 1);
}

TEST_F(ServerTest, WatchIsDecimatedExactly) {
  ServerOptions options;
  options.sample_rate_hz = 1000;
  start(options);
  LineClient every = connect();
  LineClient tenth = connect();
  LineClient odd = connect();
  LineClient control = connect();
  EXPECT_EQ(every.request(R"({"cmd":"watch"})", "WATCH")["rate_hz"], 1000);
  EXPECT_EQ(tenth.request(R"({"cmd":"watch","rate_hz":100})", "WATCH")["rate_hz"], 100);
  EXPECT_EQ(odd.request(R"({"cmd":"watch","rate_hz":30})", "WATCH")["rate_hz"], 30);
  publish(1000);
  settle(control);
  auto count = [](LineClient& c) {
    int n = 0;
    std::uint64_t last_seq = 0;
    bool ordered = true;
    for (;;) {
      const json m = c.read_json(300);
      if (m.is_null()) break;
      if (m["class"] != "OMEGA") continue;
      ordered = ordered && m["seq"].get<std::uint64_t>() > last_seq;
      last_seq = m["seq"];
      ++n;
    }
    EXPECT_TRUE(ordered);
    return n;
  };
  EXPECT_EQ(count(every), 1000);
  EXPECT_EQ(count(tenth), 100);
  EXPECT_EQ(count(odd), 30);
}

TEST_F(ServerTest, UnwatchStopsTheStream) {
  start({});
  LineClient client = connect();
  client.request(R"({"cmd":"watch","rate_hz":1000})", "WATCH");
  publish(10);
  settle(client);
  const json off = client.request(R"({"cmd":"unwatch"})", "WATCH");
  EXPECT_EQ(off["enable"], false);
  while (!client.read_json(100).is_null()) {
  }
  publish(50);
  settle(client);
  EXPECT_TRUE(client.read_json(200).is_null()) << "nothing after unwatch";
}

TEST_F(ServerTest, SlowReaderIsToldHowManyItLostAndStalledWatcherIsDropped) {
  ServerOptions options;
  options.queue_bytes = 8 * 1024;
  options.stall_timeout_ns = 300'000'000;
  start(options);
  LineClient reader = connect();
  LineClient stalled = connect();
  reader.request(R"({"cmd":"watch"})", "WATCH");
  stalled.request(R"({"cmd":"watch","raw":true})", "WATCH");
  // Enough to fill the stalled client's socket buffer and its 8 KiB queue.
  for (int round = 0; round < 20; ++round) {
    publish(200);
    int got = 0;
    while (got < 200) {
      const json m = reader.read_json(1000);
      ASSERT_FALSE(m.is_null()) << "the reading client must keep its full rate";
      if (m["class"] == "OMEGA") {
        ++got;
        EXPECT_FALSE(m.contains("dropped")) << "the reader lost nothing";
      }
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  publish(10);
  settle(reader);
  const json status = reader.request(R"({"cmd":"status"})", "STATUS");
  EXPECT_GE(status["clients"]["messages_dropped"].get<int>(), 100);
  EXPECT_EQ(status["clients"]["dropped_stalled"], 1);
  EXPECT_EQ(status["clients"]["connected"], 1);
  // The stalled client finds its stream ended, after the messages that fit.
  std::uint64_t seen = 0;
  while (!stalled.read_json(500).is_null()) ++seen;
  EXPECT_GT(seen, 10u);
  EXPECT_TRUE(stalled.closed_by_peer(500));
}

TEST_F(ServerTest, DroppedCountArrivesInTheNextMessage) {
  ServerOptions options;
  options.queue_bytes = 4 * 1024;
  options.stall_timeout_ns = 60 * kNsPerSecond;
  start(options);
  LineClient client = connect();
  client.request(R"({"cmd":"watch"})", "WATCH");
  std::uint64_t published = 0;
  for (int i = 0; i < 40; ++i) {
    publish(100);
    published += 100;
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  // Now read everything: received + announced drops account for every pair.
  std::uint64_t received = 0;
  std::uint64_t dropped = 0;
  for (int idle = 0;;) {
    const json m = client.read_json(100);
    if (m.is_null()) {
      if (++idle >= 3) break;
      publish(1);  // a later message carries the drop count
      ++published;
      continue;
    }
    if (m["class"] != "OMEGA") continue;
    ++received;
    dropped += m.value("dropped", 0u);
  }
  EXPECT_GT(dropped, 0u) << "the queue must have overflowed";
  EXPECT_EQ(received + dropped, published);
}

TEST_F(ServerTest, RefusesClientsOverTheLimitWithAnError) {
  ServerOptions options;
  options.max_clients = 3;
  start(options);
  std::vector<LineClient> clients;
  for (int i = 0; i < 3; ++i) clients.push_back(connect());
  LineClient extra(path_);
  const json refusal = extra.read_json();
  EXPECT_EQ(refusal["class"], "ERROR");
  EXPECT_NE(refusal["message"].get<std::string>().find("too many clients"), std::string::npos);
  EXPECT_TRUE(extra.closed_by_peer());
  clients.pop_back();  // one leaves: there is room again
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  LineClient again(path_);
  EXPECT_EQ(again.read_json()["class"], "VERSION");
  EXPECT_EQ(clients[0].request(R"({"cmd":"status"})", "STATUS")["clients"]["refused"], 1);
}

TEST_F(ServerTest, BadRequestsGetErrorsAndTheConnectionStaysUsable) {
  start({});
  LineClient client = connect();
  EXPECT_NE(client.request("hello", "ERROR")["message"].get<std::string>().find("not valid JSON"),
            std::string::npos);
  EXPECT_NE(client.request(R"({"cmd":"fly"})", "ERROR")["message"].get<std::string>().find(
                "unknown cmd \"fly\""),
            std::string::npos);
  const std::string big(100'000, 'x');
  const json oversized = client.request(big, "ERROR");
  EXPECT_NE(oversized["message"].get<std::string>().find("request longer than 4096 bytes"),
            std::string::npos);
  const std::string binary("\x00\x01\xff\xfe garbage \x80", 15);
  EXPECT_EQ(client.request(binary, "ERROR")["class"], "ERROR");
  // A request split over several writes is put together.
  client.send(R"({"cmd":)");
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  client.send(R"("version"})");
  client.send("\n");
  EXPECT_EQ(client.read_class("VERSION")["release"], "test");
  // Blank lines are not requests.
  client.send("\n\r\n   \n");
  EXPECT_EQ(client.request(R"({"cmd":"version"})", "VERSION")["class"], "VERSION");
}

TEST_F(ServerTest, FloodOfBadRequestsClosesTheConnection) {
  ServerOptions options;
  options.max_consecutive_errors = 5;
  start(options);
  LineClient client = connect();
  std::string flood;
  for (int i = 0; i < 10; ++i) flood += "nonsense\n";
  client.send(flood);
  int errors = 0;
  for (;;) {
    const json m = client.read_json(500);
    if (m.is_null()) break;
    errors += m["class"] == "ERROR" ? 1 : 0;
  }
  EXPECT_EQ(errors, 6) << "five answers and the closing notice";
  EXPECT_TRUE(client.closed_by_peer());
}

TEST_F(ServerTest, HalfClosedClientStillGetsItsReply) {
  start({});
  publish(1);
  LineClient client = connect();
  client.send("{\"cmd\":\"get\"}\n");
  shutdown(client.fd(), SHUT_WR);
  EXPECT_EQ(client.read_class("OMEGA")["seq"], 1);
  EXPECT_TRUE(client.closed_by_peer());
}

}  // namespace
}  // namespace omega::service

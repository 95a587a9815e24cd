// The protocol's typed messages (services/protocol/messages.hpp): what the
// daemon writes reads back as the same message, docs/protocol.md's examples
// read as the messages they show, and a line that is not one says why.
#include "protocol/messages.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "omegad/protocol.hpp"
#include "omegad/status_report.hpp"

namespace omega::protocol {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

template <typename T>
T decoded_as(const std::string& line) {
  const Message message = decode(line);
  EXPECT_TRUE(std::holds_alternative<T>(message)) << line;
  return std::holds_alternative<T>(message) ? std::get<T>(message) : T{};
}

std::string decode_error(const std::string& line) {
  try {
    (void)decode(line);
  } catch (const DecodeError& error) {
    return error.what();
  }
  ADD_FAILURE() << "decoded: " << line;
  return "";
}

TEST(Messages, VersionErrorWatchAndReloadReadBackAsWritten) {
  const Version version = decoded_as<Version>(encode(Version{"1.2.3", 1}));
  EXPECT_EQ(version.release, "1.2.3");
  EXPECT_EQ(version.proto, 1);
  EXPECT_EQ(encode(Version{"1.2.3", 1}),
            "{\"class\":\"VERSION\",\"release\":\"1.2.3\",\"proto\":1}\n");

  const std::string awkward = "a \"quoted\" thing\n on two lines";
  EXPECT_EQ(decoded_as<Error>(encode(Error{awkward})).message, awkward);

  // The rate as docs/protocol.md shows it: 20, not 20.0.
  EXPECT_EQ(encode(Watch{true, 20.0, false}),
            "{\"class\":\"WATCH\",\"enable\":true,\"rate_hz\":20,\"raw\":false}\n");
  const Watch watch = decoded_as<Watch>(encode(Watch{true, 12.5, true}));
  EXPECT_TRUE(watch.enable);
  EXPECT_EQ(watch.rate_hz, 12.5);
  EXPECT_TRUE(watch.raw);
  EXPECT_EQ(encode(Watch{}), "{\"class\":\"WATCH\",\"enable\":false}\n");
  EXPECT_FALSE(decoded_as<Watch>(encode(Watch{})).enable);

  const Reload reload = decoded_as<Reload>(encode(Reload{false, "refused: 3:1", "2024-05-02"}));
  EXPECT_FALSE(reload.ok);
  EXPECT_EQ(reload.message, "refused: 3:1");
  EXPECT_EQ(reload.time, "2024-05-02");
}

/// A pair with every field the daemon can send, raw part and loss included.
service::PublishedSample full_sample() {
  service::PublishedSample s;
  s.seq = 4711;
  s.t_mono_ns = 123'456'789'012'345;
  s.omega = 1.2734000000000001;  // not a round number: bits, not digits, must survive
  s.sigma = 0.0021;
  s.omega_c = 1.2711;
  s.omega_t = -1.0 / 3.0;
  s.alpha = -0.4912;
  s.gyro = {{{0.0012, 1.2741, -0.0008}, {0.0009, 1.2729, 0.0011}}};
  s.raw_accel = {{{0.1, -9.80665, 0.25}, {0.3, 9.7, -0.05}}};
  s.raw_gyro = {{{0.01, 0.02, 0.03}, {-0.01, -0.02, 1e-9}}};
  s.temperature_c = {31.25, 30.5};
  s.counts = {{{100, -16384, 41, -2000, 5, 6, 7, 0}, {-1, 2, -3, 4, -5, 6, -32768, 0}}};
  s.fsync = {1, 0};
  s.read_done_ns = {123'456'790'000'000, 123'456'790'400'000};
  s.raw_valid = true;
  s.truth_omega = 1.2738;
  s.truth_alpha = -0.4907;
  s.flags = omega::kFlagSynced | omega::kFlagConverged;
  return s;
}

std::string omega_line(const service::PublishedSample& s, bool raw, std::uint64_t dropped) {
  fmt::memory_buffer buffer;
  service::encode_omega_open(s, 1'700'000'000'000'000'000 - s.t_mono_ns, raw, buffer);
  service::close_message(buffer, dropped);
  return {buffer.data(), buffer.size()};
}

TEST(Messages, OmegaReadsBackBitForBitFromTheDaemonsEncoder) {
  const service::PublishedSample s = full_sample();
  const Omega m = decoded_as<Omega>(omega_line(s, true, 3));
  EXPECT_EQ(m.seq, s.seq);
  EXPECT_EQ(m.t_mono_ns, s.t_mono_ns);
  EXPECT_EQ(m.time, "2023-11-14T22:13:20.000Z");
  EXPECT_EQ(m.omega, s.omega);
  EXPECT_EQ(m.sigma, s.sigma);
  EXPECT_EQ(m.omega_c, s.omega_c);
  EXPECT_EQ(m.omega_t, s.omega_t);
  EXPECT_EQ(m.alpha, s.alpha);
  ASSERT_TRUE(m.gyro.has_value());
  EXPECT_EQ(*m.gyro, s.gyro);
  EXPECT_EQ(m.flags, (std::vector<std::string>{"synced", "converged"}));
  EXPECT_TRUE(m.has_flag("converged"));
  EXPECT_FALSE(m.has_flag("fault"));
  EXPECT_EQ(m.truth_omega, s.truth_omega);
  EXPECT_EQ(m.truth_alpha, s.truth_alpha);
  EXPECT_EQ(m.dropped, 3u);
  ASSERT_TRUE(m.raw.has_value());
  EXPECT_EQ(m.raw->accel, s.raw_accel);
  EXPECT_EQ(m.raw->gyro, s.raw_gyro);
  EXPECT_EQ(m.raw->temperature_c, s.temperature_c);
  for (std::size_t i = 0; i < 2; ++i) {
    for (std::size_t k = 0; k < 7; ++k) EXPECT_EQ(m.raw->counts[i][k], s.counts[i][k]) << i << k;
    EXPECT_EQ(m.raw->fsync[i], s.fsync[i]);
    EXPECT_EQ(m.raw->read_done_ns[i], s.read_done_ns[i]);
  }

  // A negative zero keeps its sign: "-0" would read back as the integer 0.
  service::PublishedSample zero = s;
  zero.omega = -0.0;
  zero.alpha = 0.0;
  const Omega z = decoded_as<Omega>(omega_line(zero, false, 0));
  ASSERT_TRUE(z.omega.has_value());
  EXPECT_EQ(*z.omega, 0.0);
  EXPECT_TRUE(std::signbit(*z.omega));
  ASSERT_TRUE(z.alpha.has_value());
  EXPECT_FALSE(std::signbit(*z.alpha));

  // Before the first estimate: no omega, no gyro, no raw part, nothing lost.
  service::PublishedSample bare;
  bare.seq = 1;
  bare.flags = omega::kFlagSimulated;
  const Omega b = decoded_as<Omega>(omega_line(bare, false, 0));
  EXPECT_FALSE(b.omega.has_value());
  EXPECT_FALSE(b.sigma.has_value());
  EXPECT_FALSE(b.gyro.has_value());
  EXPECT_FALSE(b.raw.has_value());
  EXPECT_FALSE(b.truth_omega.has_value());
  EXPECT_EQ(b.dropped, 0u);
  EXPECT_EQ(b.flags, std::vector<std::string>{"simulated"});
}

TEST(Messages, StatusReadsBackAsTheDaemonWroteIt) {
  const service::Config config =
      *service::load_config(std::string(OMEGA_SOURCE_DIR) + "/config/sim.toml").config;
  const service::RigPlan plan = service::plan_rig(config);
  const nlohmann::ordered_json pipeline = {{"sample_rate_hz", 200.0}};
  service::CalibrationIdentity calibration;
  calibration.file = "/var/lib/omegad/calibration.toml";
  calibration.applied = true;
  calibration.method = "relative";
  calibration.digest = "5c1e0b";
  omega::AcquisitionCounters counters;
  counters.pairs = 2480;
  counters.skew = {2480, 402113, 455000, 520000, 610222};
  service::SamplerSnapshot sensors;
  sensors.sensors[1].healthy = 1;
  std::snprintf(sensors.sensors[1].last_error.data(), sensors.sensors[1].last_error.size(), "%s",
                "NACK at 0x69");
  const Reload last_reload{false, "refused", "2024-05-02T09:00:00.000Z"};
  const service::RecorderStatus record{
      true,
      "/var/lib/omegad/run.csv",
      1,
      99,
      0,
      "",
      service::RecorderStatus::Streams{true, "/var/lib/omegad/run.streams.csv", 1234, ""}};
  service::RealtimeOutcome realtime;
  realtime.problems = "SCHED_FIFO: not permitted";
  std::vector<service::FaultProgress> faults(1);
  faults[0].phase = service::FaultPhase::kActive;
  faults[0].applied_ns = 1'402'190'042'317;
  const Status written = service::status_report(service::StatusFacts{
      .config = config,
      .plan = plan,
      .release = "0.1.0",
      .pid = 4242,
      .uptime_s = 12.5,
      .ready = true,
      .pipeline = pipeline,
      .pair_rate_hz = 199.75,
      .message_rate_hz = 220.0,
      .filter_delay_s = 0.0505,
      .pairs_estimated = 2480,
      .valid_pairs = 2470,
      .hardware_synchronous = true,
      .counters = counters,
      .sensors = &sensors,
      .latest = nullptr,
      .inconsistencies = 2,
      .calibration = calibration,
      .last_reload = &last_reload,
      .record = &record,
      .realtime = realtime,
      .simulated = true,
      .faults = &faults,
  });
  const std::string line = encode(written);
  const Status read = decoded_as<Status>(line);
  // Every field, by the message each one writes.
  EXPECT_EQ(to_json(read), to_json(written));
  EXPECT_EQ(encode(read), line);
  // And a few by name, as a client uses them.
  EXPECT_EQ(read.sampling.rate_hz, config.sampling.rate_hz);
  EXPECT_EQ(read.sampling.measured_rate_hz, 199.75);
  EXPECT_EQ(read.skew_ns.median, 455000);
  EXPECT_EQ(read.sensors.at(1).driver->last_error, "NACK at 0x69");
  EXPECT_FALSE(read.estimator.converged.has_value()) << "no estimate yet";
  EXPECT_EQ(read.calibration.last_reload->message, "refused");
  EXPECT_FALSE(read.calibration.identity.has_value());
  EXPECT_EQ(read.record->rows, 99u);
  ASSERT_TRUE(read.record->streams.has_value());
  EXPECT_EQ(read.record->streams->file, "/var/lib/omegad/run.streams.csv");
  EXPECT_EQ(read.record->streams->events, 1234u);
  EXPECT_FALSE(read.record->streams->error.has_value());
  EXPECT_EQ(read.realtime.problems, "SCHED_FIFO: not permitted");
  ASSERT_TRUE(read.simulation.has_value());
  EXPECT_EQ(read.simulation->faults->at(0).phase, "active");
  EXPECT_EQ(read.simulation->faults->at(0).applied_mono_ns, 1'402'190'042'317);
  EXPECT_FALSE(read.simulation->faults->at(0).cleared_mono_ns.has_value());
  EXPECT_FALSE(read.clients.has_value()) << "the server adds them";
}

/// The ```json blocks of docs/protocol.md, one message per line or object.
std::vector<std::string> documented_messages() {
  std::ifstream in(std::string(OMEGA_SOURCE_DIR) + "/docs/protocol.md");
  std::vector<std::string> messages;
  std::string line;
  std::string block;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line == "```json") {
      inside = true;
      block.clear();
    } else if (inside && line == "```") {
      inside = false;
      // A block is one object over several lines, or one per line; a
      // fragment with placeholders (the raw part of OMEGA) is neither.
      if (json::accept(block)) {
        messages.push_back(block);
      } else {
        std::istringstream lines(block);
        for (std::string one; std::getline(lines, one);) {
          if (json::accept(one)) messages.push_back(one);
        }
      }
    } else if (inside) {
      block += line + "\n";
    }
  }
  return messages;
}

TEST(Messages, EveryExampleOfDocsProtocolMdDecodes) {
  std::size_t decoded = 0;
  std::set<std::string> classes;
  for (const std::string& text : documented_messages()) {
    const json object = json::parse(text);
    if (!object.contains("class")) continue;  // a request
    std::string flat = object.dump();
    Message message;
    ASSERT_NO_THROW(message = decode(flat)) << flat;
    EXPECT_FALSE(std::holds_alternative<Unknown>(message)) << "a class nobody reads: " << flat;
    classes.insert(std::string(class_of(message)));
    ++decoded;
  }
  EXPECT_GE(decoded, 7u);
  EXPECT_EQ(classes,
            (std::set<std::string>{"VERSION", "STATUS", "OMEGA", "WATCH", "RELOAD", "ERROR"}));
}

TEST(Messages, ALineThatIsNoMessageSaysWhy) {
  EXPECT_EQ(decode_error("{\"class\":"), "not JSON");
  EXPECT_EQ(decode_error("[1,2]"), "[1,2] is not an object");
  EXPECT_EQ(decode_error("{\"seq\":1}"), "a message without a \"class\" string");
  EXPECT_EQ(decode_error(R"({"class":"STATUS","sampling":{"rate_hz":"fast"}})"),
            "STATUS.sampling.rate_hz is \"fast\", not an integer");
  EXPECT_EQ(decode_error(R"({"class":"STATUS","sensors":[{"address":104}]})"),
            "STATUS.sensors[0].address is 104, not a string");
  EXPECT_EQ(decode_error(R"({"class":"OMEGA","seq":1,"t_mono_ns":2,"flags":"converged"})"),
            "OMEGA.flags is \"converged\", not an array");
  EXPECT_EQ(decode_error(R"({"class":"OMEGA","t_mono_ns":2})"),
            "OMEGA lacks \"seq\" or \"t_mono_ns\"");
  EXPECT_THAT(decode_error(R"({"class":"OMEGA","seq":1,"t_mono_ns":2,"gyro":[[1,2,3]]})"),
              HasSubstr("OMEGA.gyro is [[1,2,3]], not [[x, y, z], [x, y, z]]"));
  EXPECT_EQ(decode_error(R"({"class":"STATUS","acquisition":{"pairs":-1}})"),
            "STATUS.acquisition.pairs is -1, not a count (an integer >= 0)");
  // A class this version does not know is no error: new classes do not
  // change the protocol's version.
  const Message later = decode(R"({"class":"SKY","planets":7})");
  ASSERT_TRUE(std::holds_alternative<Unknown>(later));
  EXPECT_EQ(class_of(later), "SKY");
  // A field this version does not know is ignored, for the same reason.
  EXPECT_EQ(decoded_as<Version>(R"({"class":"VERSION","release":"9","proto":1,"new":[]})").release,
            "9");
}

TEST(Messages, TheWatchRequestAsAClientSendsIt) {
  EXPECT_EQ(watch_request(std::nullopt, false), R"({"cmd":"watch"})");
  EXPECT_EQ(watch_request(10.0, true), R"({"cmd":"watch","rate_hz":10.0,"raw":true})");
  const service::RequestParse parsed = service::parse_request(watch_request(12.5, true), 200.0);
  ASSERT_TRUE(parsed.request.has_value()) << parsed.error;
  EXPECT_EQ(parsed.request->rate_hz, 12.5);
  EXPECT_TRUE(parsed.request->raw);
}

}  // namespace
}  // namespace omega::protocol

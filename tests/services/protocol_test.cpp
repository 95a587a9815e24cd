// Request parsing and OMEGA encoding: what the protocol document promises.
#include "omegad/protocol.hpp"
#include "protocol/pipeline_json.hpp"

#include "allocation_counter.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace omega::service {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

std::string error_of(std::string_view line) {
  const RequestParse parse = parse_request(line, 1000.0);
  EXPECT_FALSE(parse.request.has_value()) << line;
  return parse.error;
}

TEST(Request, EachCommandParses) {
  EXPECT_EQ(parse_request(R"({"cmd":"version"})", 1000).request->kind, Request::Kind::kVersion);
  EXPECT_EQ(parse_request(R"({"cmd":"status"})", 1000).request->kind, Request::Kind::kStatus);
  EXPECT_EQ(parse_request(R"({"cmd":"get"})", 1000).request->kind, Request::Kind::kGet);
  EXPECT_EQ(parse_request(R"({"cmd":"unwatch"})", 1000).request->kind, Request::Kind::kUnwatch);
  EXPECT_EQ(parse_request(R"({"cmd":"reload"})", 1000).request->kind, Request::Kind::kReload);
  const Request watch =
      *parse_request(R"( {"cmd":"watch","rate_hz":12.5,"raw":true} )", 1000).request;
  EXPECT_EQ(watch.kind, Request::Kind::kWatch);
  EXPECT_DOUBLE_EQ(*watch.rate_hz, 12.5);
  EXPECT_TRUE(watch.raw);
  const Request every = *parse_request(R"({"cmd":"watch"})", 1000).request;
  EXPECT_FALSE(every.rate_hz.has_value()) << "no rate means every pair";
  EXPECT_FALSE(every.raw);
}

TEST(Request, ErrorsSayWhatWasWrong) {
  EXPECT_THAT(error_of("hello"), HasSubstr("malformed request: not valid JSON"));
  EXPECT_THAT(error_of("[1,2]"), HasSubstr("request [1,2] is not a JSON object"));
  EXPECT_THAT(error_of(R"({"command":"get"})"), HasSubstr("request has no \"cmd\" string"));
  EXPECT_THAT(
      error_of(R"({"cmd":"gte"})"),
      HasSubstr(
          "unknown cmd \"gte\"; cmd is one of: version, status, get, watch, unwatch, reload"));
  EXPECT_THAT(error_of(R"({"cmd":"reload","file":"/etc/shadow"})"),
              HasSubstr("unknown key \"file\" for cmd \"reload\""))
      << "a client names no file";
  EXPECT_THAT(error_of(R"({"cmd":"watch","rate":10})"),
              HasSubstr("unknown key \"rate\" for cmd \"watch\"; allowed keys: cmd, rate_hz, raw"));
  EXPECT_THAT(error_of(R"({"cmd":"get","rate_hz":10})"), HasSubstr("unknown key \"rate_hz\""));
  EXPECT_THAT(error_of(R"({"cmd":"watch","rate_hz":0})"),
              HasSubstr("rate_hz 0 is not allowed; allowed: a number > 0 and <= 1000"));
  EXPECT_THAT(error_of(R"({"cmd":"watch","rate_hz":1001})"), HasSubstr("rate_hz 1001"));
  EXPECT_THAT(error_of(R"({"cmd":"watch","rate_hz":"10"})"), HasSubstr("rate_hz \"10\""));
  EXPECT_THAT(error_of(R"({"cmd":"watch","raw":1})"),
              HasSubstr("raw 1 is not allowed; allowed: true or false"));
}

TEST(Request, BinaryGarbageIsAnErrorWithValidUtf8) {
  const std::string garbage("{\"cmd\":\"\xff\xfe\"}");
  const std::string error = encode_error(error_of(garbage));
  EXPECT_FALSE(json::parse(error, nullptr, false).is_discarded()) << "the ERROR must be valid JSON";
}

PublishedSample full_sample() {
  PublishedSample s;
  s.seq = 42;
  s.t_mono_ns = 5'000'000'000;
  s.omega = 1.25;
  s.sigma = 0.002;
  s.omega_c = 1.2;
  s.omega_t = 1.3;
  s.alpha = -0.5;
  s.gyro = {{{0.0, 1.24, 0.0}, {0.01, 1.26, -0.01}}};
  s.flags = kFlagSynced | kFlagConverged;
  return s;
}

json encode(const PublishedSample& s, bool raw, std::uint64_t dropped = 0) {
  fmt::memory_buffer buffer;
  encode_omega_open(s, 1'700'000'000'000'000'000 - s.t_mono_ns, raw, buffer);
  close_message(buffer, dropped);
  const std::string text(buffer.data(), buffer.size());
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(text.find('\n'), text.size() - 1) << "one line per message";
  return json::parse(text);
}

TEST(Omega, CarriesEveryDocumentedField) {
  const json m = encode(full_sample(), false);
  EXPECT_EQ(m["class"], "OMEGA");
  EXPECT_EQ(m["seq"], 42);
  EXPECT_EQ(m["t_mono_ns"], 5'000'000'000);
  EXPECT_EQ(m["time"], "2023-11-14T22:13:20.000Z");
  EXPECT_DOUBLE_EQ(m["omega"].get<double>(), 1.25);
  EXPECT_DOUBLE_EQ(m["sigma"].get<double>(), 0.002);
  EXPECT_DOUBLE_EQ(m["omega_c"].get<double>(), 1.2);
  EXPECT_DOUBLE_EQ(m["omega_t"].get<double>(), 1.3);
  EXPECT_DOUBLE_EQ(m["alpha"].get<double>(), -0.5);
  ASSERT_EQ(m["gyro"].size(), 2u);
  EXPECT_DOUBLE_EQ(m["gyro"][1][2].get<double>(), -0.01);
  EXPECT_EQ(m["flags"], json::array({"synced", "converged"}));
  EXPECT_FALSE(m.contains("raw"));
  EXPECT_FALSE(m.contains("truth"));
  EXPECT_FALSE(m.contains("dropped"));
}

TEST(Omega, MissingValuesAreOmittedNotZero) {
  PublishedSample s = full_sample();
  s.omega_c = kMissing;
  s.gyro[1][0] = kMissing;
  s.flags = kFlagGated | kFlagFault;
  const json m = encode(s, false);
  EXPECT_FALSE(m.contains("omega_c"));
  EXPECT_FALSE(m.contains("gyro")) << "a partly missing gyro pair is left out whole";
  EXPECT_TRUE(m.contains("omega"));
  EXPECT_EQ(m["flags"], json::array({"gated", "fault"}));
}

TEST(Omega, RawAndTruthAndDropped) {
  PublishedSample s = full_sample();
  s.raw_valid = true;
  s.raw_accel = {{{0.1, 9.8, 0.2}, {0.3, 9.7, 0.4}}};
  s.raw_gyro = {{{0.0, 1.0, 0.0}, {0.0, 1.1, 0.0}}};
  s.temperature_c = {25.5, 26.0};
  s.counts = {{{1, 2, 3, 4, 5, 6, 7, 0}, {-1, -2, -3, -4, -5, -6, -7, 0}}};
  s.fsync = {1, 1};
  s.read_done_ns = {5'000'100'000, 5'000'500'000};
  s.truth_omega = 1.2501;
  s.truth_alpha = -0.49;
  const json m = encode(s, true, 17);
  EXPECT_DOUBLE_EQ(m["raw"]["accel"][1][1].get<double>(), 9.7);
  EXPECT_EQ(m["raw"]["counts"][1][6], -7);
  EXPECT_EQ(m["raw"]["fsync"], json::array({1, 1}));
  EXPECT_EQ(m["raw"]["read_done_ns"][1], 5'000'500'000);
  EXPECT_DOUBLE_EQ(m["raw"]["temperature_c"][0].get<double>(), 25.5);
  EXPECT_DOUBLE_EQ(m["truth"]["omega"].get<double>(), 1.2501);
  EXPECT_DOUBLE_EQ(m["truth"]["alpha"].get<double>(), -0.49);
  EXPECT_EQ(m["dropped"], 17);
  EXPECT_FALSE(encode(s, false).contains("raw")) << "raw only when asked for";
}

TEST(Omega, EncodingAllocatesNothingOnceTheBufferHasGrown) {
  PublishedSample s = full_sample();
  s.raw_valid = true;
  s.truth_omega = 1.0;
  fmt::memory_buffer buffer;
  encode_omega_open(s, 0, true, buffer);  // grows the buffer once
  const std::uint64_t before = test::allocation_count();
  for (int i = 0; i < 1000; ++i) {
    buffer.clear();
    s.seq = static_cast<std::uint64_t>(i);
    encode_omega_open(s, 1'700'000'000'000'000'000, i % 2 == 0, buffer);
    close_message(buffer, static_cast<std::uint64_t>(i % 3));
  }
  EXPECT_EQ(test::allocation_count() - before, 0u) << "the server encodes every pair this way";
}

TEST(Omega, TimeHasMillisecondsInUtc) {
  fmt::memory_buffer out;
  append_utc_time(out, 1'700'000'000'123'999'999);
  EXPECT_EQ(std::string(out.data(), out.size()), "2023-11-14T22:13:20.123Z");
}

TEST(Omega, EveryFlagHasAName) {
  fmt::memory_buffer out;
  append_flags(out, (1u << kPublishedFlagCount) - 1);
  const json flags = json::parse(std::string(out.data(), out.size()));
  ASSERT_EQ(flags.size(), static_cast<std::size_t>(kPublishedFlagCount));
  for (const auto& name : flags) EXPECT_NE(name, "unknown");
}

TEST(Protocol, VersionAndError) {
  const json version = json::parse(encode_version("1.2.3"));
  EXPECT_EQ(version["class"], "VERSION");
  EXPECT_EQ(version["release"], "1.2.3");
  EXPECT_EQ(version["proto"], kProtocolVersion);
  const json error = json::parse(encode_error("a \"quoted\" thing\n"));
  EXPECT_EQ(error["class"], "ERROR");
  EXPECT_EQ(error["message"], "a \"quoted\" thing\n");
}

TEST(PipelineJson, EverySettingReadsBackBitForBit) {
  PipelineConfig config;
  config.sample_rate_hz = 333.0;
  config.filter_order = 6;
  config.filter_cutoff_hz = 7.0 / 3.0;
  config.baseline_m = Vec3(0.1, -0.2, 0.533);
  config.sign_axis = Vec3(0.6, 0.8, 0.0);
  AccelErrorModel& e = config.estimators.accel_errors;
  e.noise_bandwidth_hz = 289.02652413026095;
  e.bias_sigma_mps2 = 0.1 * kStandardGravity;
  e.scale_sigma = 1.0 / 3.0;
  e.misalignment_sigma_rad = 0.3 * kDegToRad;
  config.max_gap_s = 0.125;
  config.hold_on_tag_mismatch = false;
  config.estimators.fused.sign_from_gyro = true;
  config.estimators.fused.gyro_bias_bound_radps = 2.0 * kDegToRad;
  // Through the text, as a client reads it off the socket.
  const std::string text = protocol::pipeline_json(config).dump();
  const PipelineConfig back = protocol::pipeline_from_json(nlohmann::json::parse(text));
  EXPECT_EQ(back.sample_rate_hz, config.sample_rate_hz);
  EXPECT_EQ(back.filter_order, config.filter_order);
  EXPECT_EQ(back.filter_cutoff_hz, config.filter_cutoff_hz);
  EXPECT_EQ(back.baseline_m, config.baseline_m);
  EXPECT_EQ(back.sign_axis, config.sign_axis);
  const AccelErrorModel& b = back.estimators.accel_errors;
  EXPECT_EQ(b.noise_bandwidth_hz, e.noise_bandwidth_hz);
  EXPECT_EQ(b.bias_sigma_mps2, e.bias_sigma_mps2);
  EXPECT_EQ(b.scale_sigma, e.scale_sigma);
  EXPECT_EQ(b.misalignment_sigma_rad, e.misalignment_sigma_rad);
  EXPECT_EQ(back.max_gap_s, config.max_gap_s);
  EXPECT_EQ(back.hold_on_tag_mismatch, config.hold_on_tag_mismatch);
  EXPECT_TRUE(back.estimators.fused.sign_from_gyro);
  EXPECT_EQ(back.estimators.fused.gyro_bias_bound_radps, 2.0 * kDegToRad);
  // A daemon from before the gyro witness sends neither key: none is used.
  nlohmann::json older = protocol::pipeline_json(config);
  older.erase("sign_from_gyro");
  older.erase("gyro_bias_bound_radps");
  EXPECT_FALSE(protocol::pipeline_from_json(older).estimators.fused.sign_from_gyro);
}

TEST(PipelineJson, AMissingOrWrongFieldIsNamed) {
  nlohmann::json pipeline = protocol::pipeline_json(PipelineConfig{});
  pipeline.erase("max_gap_s");
  try {
    (void)protocol::pipeline_from_json(pipeline);
    ADD_FAILURE() << "a missing field must be refused";
  } catch (const protocol::StatusError& error) {
    EXPECT_THAT(error.what(), HasSubstr("STATUS pipeline has no \"max_gap_s\": the daemon is "
                                        "older than this client"));
  }
  pipeline = protocol::pipeline_json(PipelineConfig{});
  pipeline["sign_axis"] = {0, 1};
  try {
    (void)protocol::pipeline_from_json(pipeline);
    ADD_FAILURE() << "a vector of two must be refused";
  } catch (const protocol::StatusError& error) {
    EXPECT_THAT(error.what(), HasSubstr("\"sign_axis\" is [0,1], not three numbers"));
  }
}

}  // namespace
}  // namespace omega::service

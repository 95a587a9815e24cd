// The configuration loader: every key typed and range-checked, unknown keys
// refused, and each error naming file, line, key, the value and what is allowed.
#include "omegad/config.hpp"
#include "omegad/daemon.hpp"
#include "omegad/sensor_rig.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace omega::service {
namespace {

using ::testing::HasSubstr;

std::string only_error(const ConfigResult& result) {
  EXPECT_FALSE(result.config.has_value());
  EXPECT_EQ(result.errors.size(), 1u);
  return result.errors.empty() ? std::string() : result.errors.front().to_string();
}

TEST(Config, EmptyFileGivesTheDocumentedDefaults) {
  const ConfigResult result = parse_config("", "empty.toml");
  ASSERT_TRUE(result.config.has_value()) << result.errors.front().to_string();
  const Config& c = *result.config;
  EXPECT_EQ(c.sensors.source, SensorSource::kHardware);
  EXPECT_EQ(c.sensors.bus, "/dev/i2c-1");
  EXPECT_EQ(c.sensors.addresses[0], 0x68);
  EXPECT_EQ(c.sensors.addresses[1], 0x69);
  EXPECT_EQ(c.trigger.mode, TriggerMode::kGpioOut);
  EXPECT_EQ(c.sampling.rate_hz, 400);
  EXPECT_EQ(c.sensors.sample_rate_hz, 1000);
  EXPECT_EQ(c.sensors.bus_khz, 400);
  EXPECT_EQ(c.output.max_rate_hz, 400) << "follows the pair rate";
  EXPECT_EQ(c.filter.order, 4);
  EXPECT_DOUBLE_EQ(c.filter.cutoff_hz, 10.0);
  EXPECT_EQ(c.estimator.kind, EstimatorKind::kFused);
  EXPECT_DOUBLE_EQ(c.estimator.residuals.bias_mg, 5.0);
  EXPECT_DOUBLE_EQ(c.estimator.residuals.scale_percent, 0.5);
  EXPECT_DOUBLE_EQ(c.estimator.residuals.misalignment_deg, 0.3);
  EXPECT_TRUE(c.estimator.sign_from_gyro);
  EXPECT_DOUBLE_EQ(c.estimator.gyro_bias_bound_dps, 20.0);
  EXPECT_EQ(c.server.socket, "/run/omegad/omegad.sock");
  EXPECT_EQ(c.server.socket_mode, 0660u);
  EXPECT_EQ(c.server.max_clients, 32);
}

TEST(Config, ShippedFilesAreValid) {
  for (const char* name : {"/config/omegad.toml", "/config/sim.toml"}) {
    const ConfigResult result = load_config(std::string(OMEGA_SOURCE_DIR) + name);
    ASSERT_TRUE(result.config.has_value())
        << name << ": " << (result.errors.empty() ? "" : result.errors.front().to_string());
  }
  const Config pi = *load_config(std::string(OMEGA_SOURCE_DIR) + "/config/omegad.toml").config;
  EXPECT_EQ(pi.sensors.source, SensorSource::kHardware);
  EXPECT_EQ(pi.trigger.mode, TriggerMode::kGpioOut);
  EXPECT_EQ(pi.sensors.sample_rate_hz, 1000);
  const Config sim = *load_config(std::string(OMEGA_SOURCE_DIR) + "/config/sim.toml").config;
  EXPECT_EQ(sim.sensors.source, SensorSource::kSimulated);
  EXPECT_NEAR(sim.estimator.baseline_m.norm(), 0.533, 1e-12);
  EXPECT_DOUBLE_EQ(sim.simulation.release_deg, 30.0);
}

TEST(Config, ValuesAreRead) {
  const ConfigResult result = parse_config(R"(
[sensors]
source = "simulated"
address_1 = 0x69
address_2 = 0x68
accel_range = "8g"
gyro_range = "1000"
[trigger]
mode = "timer"
[sampling]
rate_hz = 500
[output]
max_rate_hz = 250
[estimator]
baseline_m = [0.0, 0.0, 0.25]
sign_axis = [2.0, 0.0, 0.0]
residual_bias_mg = 15
residual_scale_percent = 1.0
residual_misalignment_deg = 1.25
sign_from_gyro = false
gyro_bias_bound_dps = 2.5
[server]
socket_mode = 0o640
queue_kib = 64
)",
                                           "values.toml");
  ASSERT_TRUE(result.config.has_value()) << result.errors.front().to_string();
  const Config& c = *result.config;
  EXPECT_EQ(c.sensors.addresses[0], 0x69);
  EXPECT_EQ(c.sensors.accel_range, AccelRange::k8g);
  EXPECT_EQ(c.sensors.gyro_range, GyroRange::k1000dps);
  EXPECT_EQ(c.trigger.mode, TriggerMode::kTimer);
  EXPECT_EQ(c.sampling.rate_hz, 500);
  EXPECT_EQ(c.output.max_rate_hz, 250);
  EXPECT_DOUBLE_EQ(c.estimator.baseline_m.z(), 0.25);
  EXPECT_DOUBLE_EQ(c.estimator.sign_axis.x(), 1.0) << "the sign axis is normalised";
  EXPECT_DOUBLE_EQ(c.estimator.residuals.bias_mg, 15.0);
  EXPECT_DOUBLE_EQ(c.estimator.residuals.scale_percent, 1.0);
  EXPECT_DOUBLE_EQ(c.estimator.residuals.misalignment_deg, 1.25);
  EXPECT_FALSE(c.estimator.sign_from_gyro);
  EXPECT_DOUBLE_EQ(c.estimator.gyro_bias_bound_dps, 2.5);
  EXPECT_EQ(c.server.socket_mode, 0640u);
  EXPECT_EQ(c.server.queue_kib, 64);
}

TEST(Config, UnknownKeyNamesFileLineKeyAndSuggestsTheNearOne) {
  const std::string error = only_error(parse_config("[sampling]\n\nrate_hzz = 1000\n", "my.toml"));
  EXPECT_THAT(error, HasSubstr("my.toml:3:1: sampling.rate_hzz: unknown key (value 1000)"));
  EXPECT_THAT(error, HasSubstr("did you mean \"rate_hz\"?"));
}

TEST(Config, UnknownTableIsRefused) {
  const std::string error = only_error(parse_config("[sensor]\nbus = \"/dev/i2c-1\"\n", "a.toml"));
  EXPECT_THAT(error, HasSubstr("a.toml:1:"));
  EXPECT_THAT(error, HasSubstr("sensor: unknown key"));
  EXPECT_THAT(error, HasSubstr("did you mean \"sensors\"?"));
}

TEST(Config, OutOfRangeNamesValueAndAllowedRange) {
  const std::string error = only_error(parse_config("[filter]\norder = 12\n", "f.toml"));
  EXPECT_THAT(error, HasSubstr("f.toml:2:9: filter.order: 12 given (an integer); allowed: an "
                               "integer 1..8 (Bessel order)"));
}

TEST(Config, AResidualOfZeroIsRefusedWithWhatItMeans) {
  const std::string error =
      only_error(parse_config("[estimator]\nresidual_bias_mg = 0\n", "r.toml"));
  EXPECT_THAT(error, HasSubstr("r.toml:2:20: estimator.residual_bias_mg: 0 given"));
  EXPECT_THAT(error, HasSubstr("allowed: a number > 0 and <= 200 mg, each accelerometer's bias "
                               "left after calibration"));
}

TEST(Config, ATooLongSocketIsReportedWithTheOtherProblems) {
  const std::string text =
      "[server]\nsocket = \"/" + std::string(120, 's') + "\"\n[filter]\norder = 12\n";
  const ConfigResult result = parse_config(text, "s.toml");
  ASSERT_FALSE(result.config.has_value());
  ASSERT_EQ(result.errors.size(), 2u);
  EXPECT_THAT(result.errors[0].to_string(),
              HasSubstr("s.toml:2:10: server.socket: a path of 121 characters given"));
  EXPECT_THAT(result.errors[1].to_string(), HasSubstr("filter.order: 12 given"));
}

TEST(Config, ClockSourceTakesTheDriversNamesAndTheOldSpelling) {
  for (const NamedValue<ClockSource>& entry : kClockSourceNames) {
    const std::string text = "[sensors]\nclock_source = \"" + std::string(entry.name) + "\"\n";
    const ConfigResult result = parse_config(text, "c.toml");
    ASSERT_TRUE(result.config.has_value()) << entry.name;
    EXPECT_EQ(result.config->sensors.clock_source, entry.value) << entry.name;
  }
  const ConfigResult old = parse_config("[sensors]\nclock_source = \"external-19m\"\n", "c.toml");
  ASSERT_TRUE(old.config.has_value());
  EXPECT_EQ(old.config->sensors.clock_source, ClockSource::kPllExternal19MHz);
  const std::string error =
      only_error(parse_config("[sensors]\nclock_source = \"crystal\"\n", "c.toml"));
  EXPECT_THAT(error, HasSubstr("c.toml:2:16: sensors.clock_source: \"crystal\" given"));
  EXPECT_THAT(error, HasSubstr("\"pll-gyro-z\", \"external-32k\", \"external-19m2\""));
  EXPECT_THAT(error, ::testing::Not(HasSubstr("\"external-19m\"")));
}

TEST(Config, WrongTypeNamesTheTypeGiven) {
  const std::string error = only_error(parse_config("[sampling]\nrate_hz = \"fast\"\n", "t.toml"));
  EXPECT_THAT(error, HasSubstr("t.toml:2:11: sampling.rate_hz: \"fast\" given (a string); "
                               "allowed: an integer 1..1000 pairs per second"));
}

TEST(Config, ChipRateMustBeADivisionOfTheGyroRate) {
  const std::string error = only_error(
      parse_config("[sensors]\nsample_rate_hz = 300\n[sampling]\nrate_hz = 100\n", "r.toml"));
  EXPECT_THAT(error, HasSubstr("r.toml:2:18: sensors.sample_rate_hz: 300 given; allowed with "
                               "dlpf_cfg = 1: 1000 Hz / (1 + SMPLRT_DIV)"));
  EXPECT_TRUE(parse_config("[sensors]\ndlpf_cfg = 0\nsample_rate_hz = 4000\n", "r.toml").config)
      << "8 kHz / 2 with the DLPF off";
}

TEST(Config, CrossCheckOfADefaultSaysSo) {
  const std::string error = only_error(parse_config("[sensors]\nsample_rate_hz = 250\n", "d.toml"));
  EXPECT_THAT(error, HasSubstr("d.toml: sampling.rate_hz: 400 (the default); allowed: at most "
                               "sensors.sample_rate_hz = 250"));
}

TEST(Config, PairRateAboveTheChipRateIsRefused) {
  const std::string error = only_error(
      parse_config("[sensors]\nsample_rate_hz = 500\n[sampling]\nrate_hz = 800\n", "p.toml"));
  EXPECT_THAT(error, HasSubstr("p.toml:4:11: sampling.rate_hz: 800 given; allowed: at most "
                               "sensors.sample_rate_hz = 500"));
}

TEST(Config, FifoReadsThatStrobeUnderTwoSamplePeriodsApartAreRefusedWithWhatWorks) {
  // Each gpio-out read strobes FSYNC, dithered by up to a sample period:
  // reads every sample period would put two strobes on one sample.
  const ConfigResult result = parse_config(R"([sensors]
source = "simulated"
sample_rate_hz = 200
[trigger]
mode = "gpio-out"
[sampling]
mode = "fifo"
rate_hz = 200
read_period_ms = 5.0
)",
                                           "f.toml");
  ASSERT_TRUE(result.config.has_value());
  try {
    (void)plan_rig(*result.config);
    FAIL() << "reads every 5 ms of 200 Hz chips were planned";
  } catch (const RigError& error) {
    EXPECT_THAT(error.what(), testing::HasSubstr("sampling.read_period_ms = 5 is under two"));
    EXPECT_THAT(error.what(), testing::HasSubstr("set sampling.read_period_ms = 10 or more"));
  }
  Config two_periods = *result.config;
  two_periods.sampling.read_period_ms = 10.0;
  EXPECT_NO_THROW((void)plan_rig(two_periods));

  // 20 Hz chips would need 100 ms, past the longest read period: the fix is the rate.
  Config slow_chips = *result.config;
  slow_chips.sensors.sample_rate_hz = 20;
  slow_chips.sampling.rate_hz = 20;
  slow_chips.sampling.read_period_ms = kMaxReadPeriodMs;
  try {
    (void)plan_rig(slow_chips);
    FAIL() << "reads every 50 ms of 20 Hz chips were planned";
  } catch (const RigError& error) {
    EXPECT_THAT(error.what(), testing::HasSubstr("raise sensors.sample_rate_hz to 40 or more "
                                                 "(sampling.read_period_ms is at most 50)"));
  }
}

TEST(Config, ChoiceListsTheAllowedNames) {
  const std::string error = only_error(parse_config("[trigger]\nmode = \"gpio\"\n", "c.toml"));
  EXPECT_THAT(error, HasSubstr("trigger.mode: \"gpio\" given (a string); allowed: one of "
                               "\"gpio-out\", \"gpio-in\", \"timer\""));
}

TEST(Config, ATriggerEdgeIsOneEdgeNeverBoth) {
  const ConfigResult falling =
      parse_config("[trigger]\nmode = \"gpio-in\"\nedge = \"falling\"\n", "e.toml");
  ASSERT_TRUE(falling.config.has_value()) << falling.errors.front().to_string();
  EXPECT_EQ(falling.config->trigger.edge, GpioEdge::kFalling);
  const std::string error = only_error(parse_config("[trigger]\nedge = \"both\"\n", "e.toml"));
  EXPECT_THAT(error, HasSubstr("trigger.edge: \"both\" given (a string); allowed: one of "
                               "\"rising\", \"falling\""));
}

// The names a configuration accepts are the tables' own, so each name read
// is the name STATUS and the logs print back.
template <typename E, std::size_t N, typename Field>
void expect_every_name_read(const std::array<NamedValue<E>, N>& table, const std::string& before,
                            const std::string& key, Field field) {
  for (const auto& [value, name] : table) {
    const ConfigResult r =
        parse_config(before + key + " = \"" + std::string(name) + "\"\n", "n.toml");
    ASSERT_TRUE(r.config.has_value()) << key << " = " << name;
    EXPECT_EQ(field(*r.config), value) << key << " = " << name;
    EXPECT_EQ(to_string(value), name);
  }
}

TEST(Config, EveryNameOfEachTableIsReadAsItsValue) {
  expect_every_name_read(kTriggerModeNames, "[sensors]\nsource = \"hardware\"\n[trigger]\n", "mode",
                         [](const Config& c) { return c.trigger.mode; });
  expect_every_name_read(kAccelRangeNames, "[sensors]\n", "accel_range",
                         [](const Config& c) { return c.sensors.accel_range; });
  expect_every_name_read(kGyroRangeNames, "[sensors]\n", "gyro_range",
                         [](const Config& c) { return c.sensors.gyro_range; });
  expect_every_name_read(kEstimatorKindNames, "[estimator]\n", "kind",
                         [](const Config& c) { return c.estimator.kind; });
  expect_every_name_read(kSimErrorsNames, "[simulation]\n", "sensor_errors",
                         [](const Config& c) { return c.simulation.sensor_errors; });
}

TEST(Config, AddressOtherThanTheTwoOfTheChipIsRefused) {
  const std::string error = only_error(parse_config("[sensors]\naddress_2 = 0x70\n", "a.toml"));
  EXPECT_THAT(error, HasSubstr("a.toml:2:13: sensors.address_2: 0x70 given (an integer); allowed: "
                               "0x68 (the chip's AD0 pin low) or 0x69 (AD0 high)"));
}

TEST(Config, SameAddressTwiceIsRefused) {
  const std::string error =
      only_error(parse_config("[sensors]\naddress_1 = 0x68\naddress_2 = 0x68\n", "a.toml"));
  EXPECT_THAT(error, HasSubstr("a.toml:3:13: sensors.address_2: 0x68 given, the same as "
                               "address_1"));
}

TEST(Config, WorldWritableSocketIsRefused) {
  const std::string error =
      only_error(parse_config("[server]\nsocket_mode = \"0666\"\n", "s.toml"));
  EXPECT_THAT(error, HasSubstr("server.socket_mode: \"0666\" given"));
  EXPECT_THAT(error, HasSubstr("not world-writable"));
}

TEST(Config, SignAxisAlongTheBaselineIsRefused) {
  const std::string error = only_error(
      parse_config("[estimator]\nbaseline_m = [0.5, 0, 0]\nsign_axis = [1, 0.05, 0]\n", "e.toml"));
  EXPECT_THAT(error, HasSubstr("e.toml:3:13: estimator.sign_axis"));
  EXPECT_THAT(error, HasSubstr("perpendicular to baseline_m"));
}

TEST(Config, BaselineMustBeThreeNumbers) {
  const std::string error =
      only_error(parse_config("[estimator]\nbaseline_m = [0.5, 0]\n", "b.toml"));
  EXPECT_THAT(error, HasSubstr("estimator.baseline_m: [ 0.5, 0 ] given (an array); allowed: an "
                               "array of three numbers"));
}

TEST(Config, OutputFasterThanSamplingIsRefused) {
  const std::string error = only_error(
      parse_config("[sampling]\nrate_hz = 100\n[output]\nmax_rate_hz = 200\n", "o.toml"));
  EXPECT_THAT(error, HasSubstr("o.toml:4:15: output.max_rate_hz: 200 given; allowed: at most "
                               "sampling.rate_hz = 100"));
}

TEST(Config, CutoffAboveNyquistIsRefused) {
  const std::string error =
      only_error(parse_config("[sampling]\nrate_hz = 100\n[filter]\ncutoff_hz = 60.0\n", "n.toml"));
  EXPECT_THAT(error, HasSubstr("filter.cutoff_hz: 60 given; allowed: below half of "
                               "sampling.rate_hz (50 Hz)"));
}

TEST(Config, GpioInCannotBeSimulated) {
  const std::string error = only_error(
      parse_config("[sensors]\nsource = \"simulated\"\n[trigger]\nmode = \"gpio-in\"\n", "g.toml"));
  EXPECT_THAT(error, HasSubstr("trigger.mode: \"gpio-in\" given with sensors.source = "
                               "\"simulated\""));
}

TEST(Config, PwmNamesItsChannelTakesTheRisingEdgeAndCannotBeSimulated) {
  const ConfigResult r = parse_config(
      "[trigger]\nmode = \"pwm\"\npwm_chip = \"pwmchip2\"\npwm_channel = 1\n", "p.toml");
  ASSERT_TRUE(r.config) << (r.errors.empty() ? "" : r.errors[0].to_string());
  EXPECT_EQ(r.config->trigger.mode, TriggerMode::kPwm);
  EXPECT_EQ(r.config->trigger.pwm_chip, "pwmchip2");
  EXPECT_EQ(r.config->trigger.pwm_channel, 1);
  EXPECT_EQ(r.config->trigger.pwm_sysfs, "/sys/class/pwm");
  EXPECT_THAT(only_error(parse_config("[trigger]\nmode = \"pwm\"\nedge = \"falling\"\n", "e.toml")),
              HasSubstr("trigger.edge: \"falling\" given with mode = \"pwm\""));
  EXPECT_THAT(only_error(parse_config("[trigger]\nmode = \"pwm\"\npwm_channel = 16\n", "c.toml")),
              HasSubstr("trigger.pwm_channel: 16 given"));
  // The simulated rig has a PWM of its own; an input line nothing drives it
  // has not.
  EXPECT_TRUE(
      parse_config("[sensors]\nsource = \"simulated\"\n[trigger]\nmode = \"pwm\"\n", "s.toml")
          .config);
  EXPECT_THAT(only_error(parse_config(
                  "[sensors]\nsource = \"simulated\"\n[trigger]\nmode = \"gpio-in\"\n", "s.toml")),
              HasSubstr("trigger.mode: \"gpio-in\" given with sensors.source = \"simulated\""));
}

TEST(Config, RecordIsOffByDefaultAndTruthNeedsSimulatedSensors) {
  const Config defaults = *parse_config("", "empty.toml").config;
  EXPECT_TRUE(defaults.record.file.empty());
  EXPECT_EQ(defaults.record.reference, RecordReference::kAuto);
  const ConfigResult on = parse_config(
      "[record]\nfile = \"/var/lib/omegad/run-%Y%m%d.csv\"\nreference = \"gyro1\"\n", "r.toml");
  ASSERT_TRUE(on.config.has_value());
  EXPECT_EQ(on.config->record.file, "/var/lib/omegad/run-%Y%m%d.csv");
  EXPECT_EQ(on.config->record.reference, RecordReference::kGyro1);
  EXPECT_THAT(only_error(parse_config("[record]\nreference = \"truth\"\n", "t.toml")),
              HasSubstr("record.reference: \"truth\" given with sensors.source = \"hardware\""));
  EXPECT_THAT(only_error(parse_config("[record]\nreference = \"gyro\"\n", "t.toml")),
              HasSubstr("allowed: one of \"auto\", \"none\", \"gyro1\", \"truth\""));
}

TEST(Config, EveryErrorIsReportedInFileOrder) {
  const ConfigResult result =
      parse_config("[filter]\norder = 0\n[server]\nmax_clients = 0\nbogus = 1\n", "m.toml");
  ASSERT_EQ(result.errors.size(), 3u);
  EXPECT_EQ(result.errors[0].key, "filter.order");
  EXPECT_EQ(result.errors[0].line, 2u);
  EXPECT_EQ(result.errors[1].key, "server.max_clients");
  EXPECT_EQ(result.errors[1].line, 4u);
  EXPECT_EQ(result.errors[2].key, "server.bogus");
  EXPECT_EQ(result.errors[2].line, 5u);
}

TEST(Config, SyntaxErrorNamesTheLine) {
  const std::string error = only_error(parse_config("[sampling]\nrate_hz = = 3\n", "x.toml"));
  EXPECT_THAT(error, HasSubstr("x.toml:2:"));
  EXPECT_THAT(error, HasSubstr("not valid TOML"));
}

TEST(Config, MissingFileSaysSo) {
  const std::string error = only_error(load_config("/nonexistent/omegad.toml"));
  EXPECT_THAT(error, HasSubstr("/nonexistent/omegad.toml: (file): cannot open: No such file"));
}

TEST(Config, SectionThatIsNotATableIsRefused) {
  const std::string error = only_error(parse_config("sampling = 1000\n", "s.toml"));
  EXPECT_THAT(error, HasSubstr("s.toml:1:12: sampling: 1000 given (an integer); allowed: a table "
                               "[sampling]"));
}

}  // namespace
}  // namespace omega::service

namespace omega::service {
namespace {

TEST(Config, SimulationFaultsAreReadInOrder) {
  const ConfigResult result = parse_config(R"(
[[simulation.faults]]
kind = "vanish"
sensor = 1
at_s = 10
for_s = 5.0

[[simulation.faults]]
kind = "reset"
at_s = 2.5
)",
                                           "faults.toml");
  ASSERT_TRUE(result.config.has_value()) << result.errors.front().to_string();
  const std::vector<SimFault>& faults = result.config->simulation.faults;
  ASSERT_EQ(faults.size(), 2u);
  EXPECT_EQ(faults[0].kind, SimFaultKind::kVanish);
  EXPECT_EQ(faults[0].sensor, 1);
  EXPECT_DOUBLE_EQ(faults[0].at_s, 10.0);
  EXPECT_DOUBLE_EQ(faults[0].for_s, 5.0);
  EXPECT_EQ(faults[1].kind, SimFaultKind::kReset);
  EXPECT_EQ(faults[1].sensor, 2);  // the default
  EXPECT_DOUBLE_EQ(faults[1].for_s, 0.0);
}

TEST(Config, ABadSimulationFaultNamesItsIndexAndKey) {
  const std::string unknown_kind =
      only_error(parse_config("[[simulation.faults]]\nkind = \"brownout\"\nat_s = 1\n", "f.toml"));
  EXPECT_NE(unknown_kind.find("f.toml:2"), std::string::npos) << unknown_kind;
  EXPECT_NE(unknown_kind.find("simulation.faults[0].kind"), std::string::npos) << unknown_kind;
  EXPECT_NE(unknown_kind.find("\"vanish\""), std::string::npos) << unknown_kind;

  const std::string missing =
      only_error(parse_config("[[simulation.faults]]\nkind = \"nack\"\n", "f.toml"));
  EXPECT_NE(missing.find("simulation.faults[0].at_s"), std::string::npos) << missing;
  EXPECT_NE(missing.find("missing"), std::string::npos) << missing;

  const std::string sensor = only_error(
      parse_config("[[simulation.faults]]\nkind = \"nack\"\nat_s = 1\nsensor = 3\n", "f.toml"));
  EXPECT_NE(sensor.find("simulation.faults[0].sensor"), std::string::npos) << sensor;

  const std::string typo = only_error(
      parse_config("[[simulation.faults]]\nkind = \"nack\"\nat_s = 1\nfor = 2\n", "f.toml"));
  EXPECT_NE(typo.find("simulation.faults[0].for"), std::string::npos) << typo;
}

TEST(Config, AJitterFaultNeedsItsAmplitudeAndNoOtherFaultTakesOne) {
  const ConfigResult jitter = parse_config(
      "[[simulation.faults]]\nkind = \"jitter\"\nat_s = 2\nfor_s = 1\njitter_us = 2000\n",
      "f.toml");
  ASSERT_TRUE(jitter.config.has_value()) << jitter.errors.front().to_string();
  ASSERT_EQ(jitter.config->simulation.faults.size(), 1u);
  EXPECT_EQ(jitter.config->simulation.faults[0].kind, SimFaultKind::kJitter);
  EXPECT_DOUBLE_EQ(jitter.config->simulation.faults[0].jitter_us, 2000.0);

  const std::string missing =
      only_error(parse_config("[[simulation.faults]]\nkind = \"jitter\"\nat_s = 2\n", "f.toml"));
  EXPECT_NE(missing.find("simulation.faults[0].jitter_us"), std::string::npos) << missing;
  EXPECT_NE(missing.find("microseconds"), std::string::npos) << missing;

  const std::string misplaced = only_error(
      parse_config("[[simulation.faults]]\nkind = \"nack\"\nat_s = 2\njitter_us = 5\n", "f.toml"));
  EXPECT_NE(misplaced.find("simulation.faults[0].jitter_us"), std::string::npos) << misplaced;
  EXPECT_NE(misplaced.find("only to kind = \"jitter\""), std::string::npos) << misplaced;
}

TEST(Daemon, RootIsRefusedWithTheWayOut) {
  const std::string refusal = refuse_root(0, false);
  EXPECT_NE(refusal.find("refusing to run as root"), std::string::npos);
  EXPECT_NE(refusal.find("User=omegad"), std::string::npos) << refusal;
  EXPECT_NE(refusal.find("--allow-root"), std::string::npos) << refusal;
  EXPECT_EQ(refuse_root(0, true), "");
  EXPECT_EQ(refuse_root(1000, false), "");
}

}  // namespace
}  // namespace omega::service

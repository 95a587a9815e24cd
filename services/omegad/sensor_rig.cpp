#include "omegad/sensor_rig.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <vector>

#include "gpio/fake_gpio.hpp"
#include "gpio/gpio_errors.hpp"
#include "gpio/gpio_in_trigger.hpp"
#include "gpio/gpio_out_trigger.hpp"
#include "gpio/pwm_trigger.hpp"
#include "gpio/timer_trigger.hpp"
#include "gpio/trigger_factory.hpp"
#include "i2c/fake_i2c_bus.hpp"
#include "i2c/i2c_timing.hpp"
#include "i2c/linux_i2c_bus.hpp"
#include "mpu9150/fake_mpu9150.hpp"
#include "omega/calibration.hpp"
#include "omega/sim/imu_errors.hpp"
#include "omega/sim/pendulum.hpp"
#include "omega/sim/poses.hpp"
#include "omega/sim/rig.hpp"
#include "omega/sim/signal_source.hpp"

namespace omega::service {
namespace {

// The simulated CLKIN reference: a crystal's error, the same for both chips.
constexpr double kSimulatedClkinErrorPpm = 15.0;

/// Kernel and adapter cost of one i2c-dev transfer on a Pi, added to the wire
/// time when planning (docs/performance.md: an assumption to measure on the target).
constexpr MonoNs kLinuxTransferOverheadNs = 25'000;
/// How late a sleep on the fake bus wakes on an ordinary desktop thread.
constexpr MonoNs kSimulatedTransferOverheadNs = 60'000;
/// How late the sampling thread may wake: SCHED_FIFO on a Pi, or an ordinary thread.
constexpr MonoNs kRealtimeWakeLatencyNs = 100'000;
constexpr MonoNs kOrdinaryWakeLatencyNs = 500'000;

/// FIFO mode: the drains of both chips may take at most this share of the
/// bus; the rest is for the health checks, a slower adapter and the unknown.
constexpr double kFifoMaxBusShare = 0.9;
/// FIFO mode's strobe: short, so that it tags the first sample after its
/// edge (and the next only when the edge falls near a sample).
constexpr MonoNs kFifoStrobeWidthNs = 100'000;
/// FIFO mode with trigger.mode = "pwm": about 50 strobes a second, each
/// landing 0.382 of a sample period later in the chips' clocks than the one
/// before (the golden ratio's fraction spreads them evenly over the period).
constexpr double kFifoPwmStrobePeriodNs = 20e6;
constexpr double kFifoPwmPhaseStep = 0.382;
/// gpio-in: how long after an edge the kernel may stamp it (its interrupt
/// handler's latency on a Pi; docs/performance.md).
constexpr MonoNs kGpioInEdgeLatencyNs = 20'000;

PeriodicTiming periodic_timing(const RigPlan& plan) {
  // Half a period late still makes the tick; later than that it is counted
  // missed rather than crowding the next one.
  return PeriodicTiming{.period_ns = plan.tick_period_ns,
                        .first_tick_ns = 0,
                        .max_lateness_ns = plan.tick_period_ns / 2,
                        .stop_poll_ns = kDefaultStopPollNs,
                        .dither_ns = plan.strobe_dither_ns};
}

/// The share of the reader's time both chips' drains take at
/// `sample_rate_hz`: the bus's, and each transfer's cost to the host.
double fifo_bus_share(const Mpu9150Config& sensor, double sample_rate_hz, MonoNs read_period_ns,
                      const FakeBusTiming& wire, MonoNs overhead_ns, bool long_reads) {
  const std::size_t frame = plan_configuration(sensor).fifo_frame_bytes;
  const auto frames = static_cast<std::size_t>(
      std::ceil(sample_rate_hz * static_cast<double>(read_period_ns) * 1e-9));
  const FifoDrainCost cost = fifo_read_cost(frame, frames, long_reads);
  const MonoNs drain = wire.bits_ns(static_cast<std::uint32_t>(cost.bits)) +
                       static_cast<MonoNs>(cost.transfers) * overhead_ns;
  const MonoNs service = wire.bits_ns(i2c_timing::read_byte_bits()) + overhead_ns;
  return 2.0 * static_cast<double>(drain + service) / static_cast<double>(read_period_ns);
}

void plan_fifo(const Config& config, MonoNs overhead_ns, RigPlan& plan) {
  const FakeBusTiming wire{static_cast<std::uint32_t>(config.sensors.bus_khz) * 1000u, 0};
  const auto read_period = static_cast<MonoNs>(std::llround(config.sampling.read_period_ms * 1e6));
  const auto rate = static_cast<double>(config.sensors.sample_rate_hz);
  plan.fifo = true;
  plan.tick_period_ns = read_period;
  // Planned with plain I2C reads, which a Pi's adapter has (I2C_FUNC_I2C);
  // the rig checks the adapter it opens (SensorRig).
  plan.fifo_bus_share = fifo_bus_share(plan.sensors[0], rate, read_period, wire, overhead_ns, true);
  plan.fifo_smbus_share =
      fifo_bus_share(plan.sensors[0], rate, read_period, wire, overhead_ns, false);
  if (plan.fifo_bus_share > kFifoMaxBusShare) {
    const auto dlpf_cfg = static_cast<std::uint8_t>(config.sensors.dlpf_cfg);
    const double base = gyro_output_rate_hz(dlpf_cfg);
    double fits = 0.0;
    for (int div = 0; div < 256 && fits == 0.0; ++div) {
      const double r = base / (1 + div);
      if (r <= rate && fifo_bus_share(plan.sensors[0], r, read_period, wire, overhead_ns, true) <=
                           kFifoMaxBusShare) {
        fits = r;
      }
    }
    throw RigError(fmt::format(
        "sensors.sample_rate_hz = {} does not fit the FIFO mode on a {} kHz bus: draining both "
        "chips ({} bytes a sample{}) would take {:.0f} % of it, at most {:.0f} % allowed; the "
        "highest rate that fits is {:g} Hz (set it as sensors.sample_rate_hz and "
        "sampling.rate_hz), or raise sensors.bus_khz{}",
        config.sensors.sample_rate_hz, config.sensors.bus_khz,
        plan_configuration(plan.sensors[0]).fifo_frame_bytes,
        config.sensors.magnetometer ? " with the magnetometer" : "", 100.0 * plan.fifo_bus_share,
        100.0 * kFifoMaxBusShare, fits,
        config.sensors.magnetometer ? ", or set sensors.magnetometer = false" : ""));
  }
  const double sample_period = 1e9 / rate;
  // In gpio-out mode every read strobes FSYNC, dithered by up to a sample
  // period: reads under two periods apart can strobe less than a period
  // apart, twice on one sample or on two neighbours, and no tag can then say
  // which strobe it is.
  if (config.trigger.mode == TriggerMode::kGpioOut && read_period < 2.0 * sample_period) {
    const double least_read_ms = std::ceil(2.0 * sample_period / 1e6);
    const std::string fix =
        least_read_ms <= kMaxReadPeriodMs
            ? fmt::format(
                  "set sampling.read_period_ms = {:g} or more, or raise "
                  "sensors.sample_rate_hz",
                  least_read_ms)
            : fmt::format(
                  "raise sensors.sample_rate_hz to {:g} or more (sampling.read_period_ms "
                  "is at most {:g})",
                  std::ceil(2e3 / kMaxReadPeriodMs), kMaxReadPeriodMs);
    throw RigError(fmt::format(
        "sampling.read_period_ms = {:g} is under two sample periods ({:g} ms at "
        "sensors.sample_rate_hz = {}): each read strobes FSYNC, and strobes closer than a "
        "sample period tag the same samples, so no clock could be fitted from them; {}",
        config.sampling.read_period_ms, 2.0 * sample_period / 1e6, config.sensors.sample_rate_hz,
        fix));
  }
  plan.timing.feasible = true;
  plan.timing.read_delay_ns = 0;
  plan.timing.strobe_width_ns =
      std::min<MonoNs>(kFifoStrobeWidthNs, static_cast<MonoNs>(sample_period / 4.0));
  plan.strobe_dither_ns = std::min<MonoNs>(static_cast<MonoNs>(sample_period), read_period / 2);
  FifoAcquisitionConfig& f = plan.fifo_acquisition;
  f.read_period_ns = read_period;
  f.read_on_tick = config.trigger.mode == TriggerMode::kGpioOut;
  f.alignment.nominal_period_ns = sample_period;
  // Both boards' CLKIN on one reference (docs/install.md): one period.
  f.alignment.shared_clock = config.sensors.clock_source == ClockSource::kPllExternal32kHz ||
                             config.sensors.clock_source == ClockSource::kPllExternal19MHz;
  const bool edges_in =
      config.trigger.mode == TriggerMode::kGpioIn || config.trigger.mode == TriggerMode::kPwm;
  f.edge_latency_ns = edges_in ? kGpioInEdgeLatencyNs : 0;
  if (config.trigger.mode == TriggerMode::kPwm) {
    const double periods = std::max(1.0, std::round(kFifoPwmStrobePeriodNs / sample_period));
    plan.pwm_period_ns = std::llround((periods + kFifoPwmPhaseStep) * sample_period);
    plan.pwm_duty_ns = plan.timing.strobe_width_ns;
  }
  f.stall_timeout_ns = std::max<MonoNs>(20 * read_period, 1'000'000'000);
  try {
    validate(f);
  } catch (const std::invalid_argument& error) {
    throw RigError(error.what());
  }
}

double noise_bandwidth(double dlpf_hz, double sample_rate_hz) {
  return std::min(dlpf_hz * kPi / 2.0, sample_rate_hz / 2.0);
}

/// The simulated rig's trigger fault: no ticks over [from, until), as if the
/// strobe or the timer behind it had stopped; ticks resume afterwards (the
/// inner trigger then reports the ones it lost as missed).
class StallingTrigger final : public TriggerDecorator {
 public:
  StallingTrigger(std::unique_ptr<Trigger> inner, Clock& clock, MonoNs from, MonoNs until)
      : TriggerDecorator(std::move(inner)), clock_(clock), from_(from), until_(until) {}

  WaitResult wait(Tick& tick, MonoNs timeout_ns) noexcept override {
    const MonoNs now = clock_.now();
    if (now >= from_ && now < until_) {
      const MonoNs deadline = std::min(until_, now + timeout_ns);
      while (clock_.now() < deadline) {
        if (stopped()) return WaitResult::kStopped;
        clock_.sleep_until(std::min(deadline, clock_.now() + kDefaultStopPollNs));
      }
      if (clock_.now() < until_) return WaitResult::kTimeout;
    }
    return inner().wait(tick, timeout_ns);
  }

 private:
  Clock& clock_;
  MonoNs from_;
  MonoNs until_;
};

}  // namespace

double accel_noise_bandwidth_hz(const SensorsConfig& sensors) {
  return noise_bandwidth(accel_bandwidth_hz(static_cast<std::uint8_t>(sensors.dlpf_cfg)),
                         sensors.sample_rate_hz);
}

double gyro_noise_bandwidth_hz(const SensorsConfig& sensors) {
  return noise_bandwidth(gyro_bandwidth_hz(static_cast<std::uint8_t>(sensors.dlpf_cfg)),
                         sensors.sample_rate_hz);
}

RigPlan plan_rig(const Config& config) {
  RigPlan plan;
  const auto dlpf_cfg = static_cast<std::uint8_t>(config.sensors.dlpf_cfg);
  // load_config() has refused a rate no divider gives.
  const std::uint8_t divider = sample_rate_divider(dlpf_cfg, config.sensors.sample_rate_hz).value();
  for (std::size_t i = 0; i < 2; ++i) {
    Mpu9150Config& c = plan.sensors[i];
    c.address = config.sensors.addresses[i];
    c.clock_source = config.sensors.clock_source;
    c.sample_rate_div = divider;
    c.dlpf_cfg = dlpf_cfg;
    c.accel_range = config.sensors.accel_range;
    c.gyro_range = config.sensors.gyro_range;
    c.magnetometer = config.sensors.magnetometer;
    // Simulated chips without noise repeat themselves while the body is
    // still, which real ones never do: no repeat means a frozen output there.
    if (config.sensors.source == SensorSource::kSimulated &&
        config.simulation.sensor_errors == SimErrors::kNone) {
      c.repeats_before_stale = 0;
    }
    c.fifo = config.sampling.mode == AcquisitionMode::kFifo;
    if (const std::string problem = validate(c); !problem.empty()) {
      throw RigError(fmt::format("sensor {} (0x{:02x}): {}", i + 1, c.address, problem));
    }
  }
  plan.tick_period_ns = kNsPerSecond / config.sampling.rate_hz;
  plan.sample_period_ns = kNsPerSecond / config.sensors.sample_rate_hz;

  const bool simulated = config.sensors.source == SensorSource::kSimulated;
  const FakeBusTiming wire{static_cast<std::uint32_t>(config.sensors.bus_khz) * 1000u, 0};
  const MonoNs overhead = simulated ? kSimulatedTransferOverheadNs : kLinuxTransferOverheadNs;
  if (config.sampling.mode == AcquisitionMode::kFifo) {
    plan_fifo(config, overhead, plan);
    return plan;
  }
  const std::size_t block = plan_configuration(plan.sensors[0]).block_length;
  const SyncTimingInput timing{
      .tick_period_ns = plan.tick_period_ns,
      .sample_period_ns = plan.sample_period_ns,
      .read_ns = wire.bits_ns(i2c_timing::read_block_bits(block)) + overhead,
      .service_ns = 2 * (wire.bits_ns(i2c_timing::read_byte_bits()) + overhead),
      .wake_latency_ns =
          config.realtime.sched_fifo ? kRealtimeWakeLatencyNs : kOrdinaryWakeLatencyNs};
  // The timer strobes no FSYNC pin: there is no tag to prove, so no reason
  // to wait a sample period before reading.
  plan.timing = config.trigger.mode == TriggerMode::kTimer ? plan_free_running_timing(timing)
                                                           : plan_sync_timing(timing);
  if (!plan.timing.feasible) {
    throw RigError(fmt::format("sampling.rate_hz = {} does not fit: {}", config.sampling.rate_hz,
                               plan.timing.problem));
  }
  if (config.trigger.mode == TriggerMode::kPwm) {
    plan.pwm_period_ns = plan.tick_period_ns;
    plan.pwm_duty_ns = plan.timing.strobe_width_ns;
  }
  plan.acquisition =
      AcquisitionConfig{.read_delay_ns = plan.timing.read_delay_ns,
                        .tick_timeout_ns = std::max<MonoNs>(20 * plan.tick_period_ns, 100'000'000),
                        .tick_period_ns = plan.tick_period_ns,
                        .sample_period_ns = plan.sample_period_ns,
                        .tag_window_ns = plan.timing.tag_window_ns};
  return plan;
}

PwmSpec pwm_spec(const Config& config, const RigPlan& plan) {
  PwmSpec spec;
  spec.root = config.trigger.pwm_sysfs;
  spec.chip = config.trigger.pwm_chip;
  spec.channel = static_cast<unsigned>(config.trigger.pwm_channel);
  spec.period_ns = plan.pwm_period_ns;
  spec.duty_ns = plan.pwm_duty_ns;
  return spec;
}

std::string describe_plan(const Config& config, const RigPlan& plan) {
  if (plan.fifo) {
    return fmt::format(
        "{} pairs/s through the FIFOs, both chips sampling at {} Hz on their own clocks; read "
        "every {:g} ms ({} {}), the drains taking {:.0f} % of the bus ({:.0f} % with SMBus "
        "blocks only)",
        config.sampling.rate_hz, config.sensors.sample_rate_hz, config.sampling.read_period_ms,
        config.trigger.mode == TriggerMode::kGpioOut ? "each read strobes FSYNC" : "strobes on",
        config.trigger.mode == TriggerMode::kGpioOut
            ? fmt::format("for {:.0f} us", static_cast<double>(plan.timing.strobe_width_ns) / 1e3)
        : config.trigger.mode == TriggerMode::kPwm
            ? fmt::format("the PWM's edges, every {:g} ms",
                          static_cast<double>(plan.pwm_period_ns) / 1e6)
            : std::string("the gpio-in line"),
        100.0 * plan.fifo_bus_share, 100.0 * plan.fifo_smbus_share);
  }
  // Rounded down, as the refusal of a rate that does not fit names it: the
  // rate is a whole number and must not exceed the ceiling.
  return fmt::format(
      "{} pairs/s of at most {} on this bus, chips at {} Hz, read {:.0f} us after each strobe, "
      "strobe {:.0f} us",
      config.sampling.rate_hz, static_cast<int>(std::floor(plan.timing.max_pair_rate_hz)),
      config.sensors.sample_rate_hz, static_cast<double>(plan.timing.read_delay_ns) / 1e3,
      static_cast<double>(plan.timing.strobe_width_ns) / 1e3);
}

SensorRig::SensorRig(const Config& config, const RigPlan& plan, Clock& clock)
    : simulated_(config.sensors.source == SensorSource::kSimulated),
      sample_offset_ns_(plan.fifo ? 0 : plan.timing.read_delay_ns - plan.sample_period_ns / 2),
      sign_axis_(config.estimator.sign_axis.normalized()) {
  if (simulated_) {
    build_simulated(config, plan, clock);
  } else {
    build_hardware(config, plan, clock);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    sensors_[i] = std::make_unique<Mpu9150>(*bus_, clock, plan.sensors[i]);
  }
  if (plan.fifo && !bus_->has_long_reads() && plan.fifo_smbus_share > kFifoMaxBusShare) {
    throw RigError(fmt::format(
        "{} offers SMBus transfers only (no I2C_FUNC_I2C), and draining both FIFOs in 32-byte "
        "blocks would take {:.0f} % of the reader's time at sensors.sample_rate_hz = {}, at "
        "most {:.0f} % allowed: lower sensors.sample_rate_hz and sampling.rate_hz, lengthen "
        "sampling.read_period_ms, or use an adapter with plain I2C transfers (a Pi's i2c-1)",
        config.sensors.bus, 100.0 * plan.fifo_smbus_share, config.sensors.sample_rate_hz,
        100.0 * kFifoMaxBusShare));
  }
  try {
    if (plan.fifo) {
      auto fifo = std::make_unique<FifoAcquisition>(*trigger_, *sensors_[0], *sensors_[1], clock,
                                                    plan.fifo_acquisition);
      fifo_ = fifo.get();
      acquisition_ = std::move(fifo);
    } else {
      acquisition_ = std::make_unique<SyncAcquisition>(*trigger_, *sensors_[0], *sensors_[1], clock,
                                                       plan.acquisition);
    }
  } catch (const std::invalid_argument& error) {
    throw RigError(fmt::format("acquisition: {}", error.what()));
  }
}

SensorRig::~SensorRig() = default;

namespace {

/// The orientations simulation.pose_set names.
std::vector<sim::Quat> pose_cycle(const SimulationConfig& s) {
  if (s.pose_set == "six") {
    const auto six = sim::six_position_orientations();
    return {six.begin(), six.end()};
  }
  if (s.pose_set == "plane") {
    std::vector<sim::Quat> out;
    for (const double angle_deg : kArticleArmAnglesDeg) {
      // Sensor 1 reads g (cos a, 0, sin a) with the arm at a (in_plane_reference_mps2).
      const double a = angle_deg * kDegToRad;
      out.push_back(sim::orientation_with_up(Vec3(std::cos(a), 0.0, std::sin(a))));
    }
    return out;
  }
  return sim::random_orientations(static_cast<std::size_t>(s.pose_count), s.seed);
}

/// Sim time 0, the first release, on the daemon's monotonic clock. "start":
/// release_after_s after start-up, so the arm is at rest while the chips
/// come up and the estimators start, and a user sees the swing begin.
/// "wall": the last multiple of rerelease_period_s of UTC time, so the swing
/// carries on across restarts.
MonoNs first_release_ns(const SimulationConfig& s, MonoNs now) {
  if (s.motion_clock != "wall") return now + static_cast<MonoNs>(s.release_after_s * 1e9);
  const auto wall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                           std::chrono::system_clock::now().time_since_epoch())
                           .count();
  const auto period_ns = static_cast<std::int64_t>(s.rerelease_period_s * 1e9);
  return now - static_cast<MonoNs>(wall_ns % period_ns);
}

}  // namespace

void SensorRig::build_simulated(const Config& config, const RigPlan& plan, Clock& clock) {
  const SimulationConfig& s = config.simulation;
  sim::PendulumParams pendulum = sim::article_pendulum(s.release_deg, s.damping_per_s);
  pendulum.release_period_s = s.rerelease_period_s;
  sim::Rig rig;
  rig.sensors[0].position = Vec3(-s.sensor1_radius_m, 0.0, 0.0);
  rig.sensors[1].position = rig.sensors[0].position + config.estimator.baseline_m;
  std::array<sim::ImuErrors, 2> errors{};
  switch (s.sensor_errors) {
    case SimErrors::kResidual:
      errors = sim::draw_rig_errors(sim::ErrorSigmas::residual_after_calibration(), s.seed);
      break;
    case SimErrors::kNoise:
      errors = {sim::ImuErrors::datasheet_noise(), sim::ImuErrors::datasheet_noise()};
      break;
    case SimErrors::kNone: errors = {sim::ImuErrors::ideal(), sim::ImuErrors::ideal()}; break;
    case SimErrors::kUncalibrated:
      errors = sim::draw_rig_errors(sim::ErrorSigmas::uncalibrated(), s.seed);
      break;
  }
  const sim::SourceNoise noise{.seed = s.seed,
                               .accel_bandwidth_hz = accel_noise_bandwidth_hz(config.sensors),
                               .gyro_bandwidth_hz = gyro_noise_bandwidth_hz(config.sensors)};
  try {
    sim::check_rig(rig);
    if (s.profile == "poses") {
      motion_ = std::make_shared<const sim::StillPosesMotion>(pose_cycle(s), s.pose_hold_s,
                                                              s.pose_move_s);
    } else {
      motion_ = std::make_shared<const sim::PendulumMotion>(pendulum);
    }
    sources_ = sim::make_sources(motion_, rig, errors, noise, first_release_ns(s, clock.now()));
  } catch (const std::exception& error) {
    throw RigError(fmt::format("simulation: {}", error.what()));
  }

  const MonoNs start_ns = clock.now();
  auto bus = std::make_unique<FakeI2cBus>(
      clock, FakeBusTiming{static_cast<std::uint32_t>(config.sensors.bus_khz) * 1000u, 0},
      config.sensors.bus);
  for (std::size_t i = 0; i < 2; ++i) {
    FakeMpu9150Options options;
    // Two chips' clocks drift apart as real ones do; sensor 1 is the reference.
    options.clock_error_ppm = i == 0 ? 0.0 : s.clock_error_ppm;
    // Both simulated boards have one reference on CLKIN, as docs/install.md
    // wires it; only a clock_source that selects CLKIN samples from it.
    options.clkin_error_ppm = kSimulatedClkinErrorPpm;
    ImuSignalSource* source = sources_[i].get();
    if (!s.faults.empty()) {
      shockable_[i] = std::make_unique<ShockableSource>(*sources_[i]);
      source = shockable_[i].get();
    }
    chips_[i] = std::make_unique<FakeMpu9150>(clock, source, options);
    bus->attach(config.sensors.addresses[i], *chips_[i]);
  }
  FakeI2cBus* fake_bus = bus.get();
  bus_ = std::move(bus);

  if (config.trigger.mode == TriggerMode::kGpioOut) {
    auto line = std::make_unique<FakeGpioOutputLine>(
        fmt::format("simulated FSYNC line \"{}\"", config.trigger.line));
    for (auto& chip : chips_) {
      FakeMpu9150* target = chip.get();
      line->add_listener([target](bool level) { target->set_fsync_level(level); });
    }
    trigger_ = std::make_unique<GpioOutTrigger>(
        std::move(line), clock,
        GpioOutTriggerConfig{.timing = periodic_timing(plan),
                             .pulse_width_ns = plan.timing.strobe_width_ns});
  } else if (config.trigger.mode == TriggerMode::kPwm) {
    // A hardware PWM on both FSYNC pins, looped back to an input line the
    // kernel stamps: the chips see its edges when they happen, the trigger
    // when it wakes, with the stamp's latency (docs/install.md's wiring).
    const PwmWaveform wave{.first_rise_ns = start_ns + plan.pwm_period_ns,
                           .period_ns = plan.pwm_period_ns,
                           .high_ns = plan.pwm_duty_ns};
    for (auto& chip : chips_) chip->drive_fsync(wave);
    auto edges = std::make_unique<GpioInTrigger>(
        std::make_unique<FakePwmEdgeInput>(clock, wave, kGpioInEdgeLatencyNs, s.seed),
        GpioInTriggerConfig{.expected_period_ns = plan.pwm_period_ns, .fsync_wired = true});
    trigger_ = std::make_unique<SimulatedPwmTrigger>(std::move(edges));
  } else {
    trigger_ = std::make_unique<TimerTrigger>(clock, periodic_timing(plan));
  }
  if (s.stall_trigger_at_s > 0.0 && s.stall_trigger_for_s > 0.0) {
    const MonoNs from = clock.now() + static_cast<MonoNs>(s.stall_trigger_at_s * 1e9);
    trigger_ = std::make_unique<StallingTrigger>(
        std::move(trigger_), clock, from, from + static_cast<MonoNs>(s.stall_trigger_for_s * 1e9));
  }
  if (!s.faults.empty()) {
    FaultTargets targets{.bus = fake_bus,
                         .chips = {chips_[0].get(), chips_[1].get()},
                         .sources = {shockable_[0].get(), shockable_[1].get()},
                         .addresses = config.sensors.addresses};
    auto injecting = std::make_unique<FaultInjectingTrigger>(
        std::move(trigger_), clock, start_ns, plan.tick_period_ns, s.faults, targets);
    fault_schedule_ = injecting.get();
    trigger_ = std::move(injecting);
  }
  description_ = fmt::format(
      "simulated: {}, sensor 1 at "
      "{} m from the pivot, baseline [{}, {}, {}] m, sensor errors \"{}\"; two fake MPU-9150 at "
      "0x{:02x}/0x{:02x} on a {} kHz fake bus; trigger {}",
      s.profile == "poses"
          ? fmt::format("the body held still in {} orientations ({}), {} s each, {} s to turn",
                        pose_cycle(s).size(), s.pose_set, s.pose_hold_s, s.pose_move_s)
          : fmt::format("the article's pendulum released from {} deg (again every {} s{})",
                        s.release_deg, s.rerelease_period_s,
                        s.motion_clock == "wall" ? ", in phase with the wall clock" : ""),
      s.sensor1_radius_m, config.estimator.baseline_m.x(), config.estimator.baseline_m.y(),
      config.estimator.baseline_m.z(), to_string(s.sensor_errors), config.sensors.addresses[0],
      config.sensors.addresses[1], config.sensors.bus_khz, to_string(config.trigger.mode));
}

void SensorRig::build_hardware(const Config& config, const RigPlan& plan, Clock& clock) {
  try {
    bus_ = std::make_unique<LinuxI2cBus>(config.sensors.bus);
  } catch (const I2cOpenError& error) {
    throw RigError(error.what());
  }
  TriggerSpec spec;
  spec.mode = config.trigger.mode;
  spec.period_ns = plan.tick_period_ns;
  spec.pulse_width_ns = plan.timing.strobe_width_ns;
  spec.max_lateness_ns = plan.tick_period_ns / 2;
  spec.dither_ns = plan.strobe_dither_ns;
  // FIFO mode's gpio-in edges come from a strobe made elsewhere (a PWM), at
  // a rate of its own: the reads' period says nothing about lost edges.
  if (plan.fifo && config.trigger.mode == TriggerMode::kGpioIn) spec.period_ns = 0;
  spec.line = GpioLineSpec{config.trigger.chip, config.trigger.line, "omegad"};
  spec.edge = config.trigger.edge;
  if (config.trigger.mode == TriggerMode::kPwm) spec.pwm = pwm_spec(config, plan);
  try {
    trigger_ = make_trigger(spec, clock);
  } catch (const GpioLineError& error) {
    throw RigError(error.what());
  } catch (const PwmError& error) {
    throw RigError(fmt::format("trigger.mode = \"pwm\": {}", error.what()));
  } catch (const std::invalid_argument& error) {
    throw RigError(fmt::format("trigger: {}", error.what()));
  }
  description_ = fmt::format(
      "hardware: two MPU-9150 at 0x{:02x}/0x{:02x} on {} ({} kHz); trigger {} on {} line {}{}",
      config.sensors.addresses[0], config.sensors.addresses[1], config.sensors.bus,
      config.sensors.bus_khz, to_string(config.trigger.mode), config.trigger.chip,
      config.trigger.line,
      config.trigger.mode == TriggerMode::kPwm
          ? fmt::format(", strobed by {}/{}/pwm{} every {} ns", config.trigger.pwm_sysfs,
                        config.trigger.pwm_chip, config.trigger.pwm_channel,
                        static_cast<const PwmTrigger&>(*trigger_).pwm().period_ns())
          : std::string());
}

void SensorRig::bring_up() {
  for (std::size_t i = 0; i < 2; ++i) {
    const BringUpResult result = sensors_[i]->bring_up();
    if (!result.ok()) throw RigError(fmt::format("sensor {}: {}", i + 1, result.message));
  }
}

void SensorRig::put_to_sleep() noexcept {
  for (auto& sensor : sensors_) {
    if (sensor) sensor->put_to_sleep();
  }
}

bool SensorRig::truth(MonoNs t, Truth& out) const noexcept {
  if (!simulated_) return false;
  try {
    const sim::RigTruth truth = sources_[0]->truth(t);
    const double magnitude = truth.omega_perp.norm();
    out.omega = truth.omega_perp.dot(sign_axis_) < 0.0 ? -magnitude : magnitude;
    out.alpha = truth.alpha_perp.dot(sign_axis_);
    return true;
  } catch (const std::exception&) {
    return false;  // outside the simulated span: no truth rather than a wrong one
  }
}

std::string SensorRig::describe() const {
  return description_;
}

}  // namespace omega::service

#include "omegactl/simulate.hpp"

#include <CLI/CLI.hpp>
#include <cstdio>

#include "recording/writer.hpp"

namespace omega::ctl {

SimulateCommand::SimulateCommand(CLI::App& app)
    : Subcommand(app, "simulate",
                 "Write a recording of the simulated article pendulum, with its truth") {
  command().add_option("FILE", file_, "The recording to write")->required();
  command()
      .add_option("--seconds", options_.seconds, "Seconds after the release")
      ->required()
      ->check(CLI::Range(0.001, 86400.0));
  command()
      .add_option("--rate", options_.rate_hz, "Pairs per second (default 1000)")
      ->check(CLI::Range(1.0, 10000.0));
  command().add_option("--baseline", options_.baseline_m,
                       "D, sensor 2's distance inboard of sensor 1 in m (default 0.533)");
  command().add_option("--release", options_.release_deg, "Release angle in deg (default 30)");
  command().add_option("--seed", options_.seed, "Error and noise draw (default 1)");
  command()
      .add_option("--damping", options_.damping_per_s, "Energy decay rate in 1/s (default 0)")
      ->check(CLI::NonNegativeNumber);
  command()
      .add_option("--hold", options_.hold_s, "Seconds held at the release angle first (default 1)")
      ->check(CLI::NonNegativeNumber);
  command().add_flag("--no-errors", no_errors_, "Perfect sensors: no calibration errors, no noise");
  command().add_flag("--force", force_, "Overwrite FILE if it exists");
}

int SimulateCommand::run(const std::string& /*socket*/) {
  options_.with_errors = !no_errors_;
  const sim::PairGenerator generator = recording::make_simulation(options_);
  recording::RecordingHeader header = recording::simulation_header(options_, generator);
  header.created_utc = recording::current_utc();
  recording::RecordingWriter writer(file_, header, force_);
  const std::uint64_t pairs = recording::simulation_pairs(options_);
  for (std::uint64_t k = 0; k < pairs; ++k) {
    writer.append(recording::simulated_row(generator, k, header.sign_axis));
  }
  writer.close();
  std::printf("%llu pairs (%.1f s at %g Hz) written to %s\n",
              static_cast<unsigned long long>(pairs), static_cast<double>(pairs) / options_.rate_hz,
              options_.rate_hz, file_.c_str());
  return 0;
}

}  // namespace omega::ctl

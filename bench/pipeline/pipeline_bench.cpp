// Cost per pair of the pure core and of the wire format, with Google
// Benchmark: the whole pipeline (SI values in, calibration, the Bessel
// filter on both sensors, all three estimators), and the encoding of one
// OMEGA message as the server does it (once per pair, then closed per
// client). The pairs are generated before timing starts: the simulator is
// not measured. docs/performance.md has the figures and how to read them.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <unistd.h>

#include <memory>
#include <vector>

#include "omegad/byte_queue.hpp"
#include "omegad/protocol.hpp"
#include "swing_pairs.hpp"

namespace {

using namespace omega;

/// One pair through the pipeline, the recording run again and again; the
/// pipeline is restarted (outside the timing) at the end of the recording,
/// so every pair is one the estimators see in order.
void BM_PipelinePerPair(benchmark::State& state) {
  const double rate_hz = static_cast<double>(state.range(0));
  const std::vector<SamplePair> pairs =
      bench::swing_pairs(rate_hz, static_cast<std::size_t>(20.0 * rate_hz));
  auto pipeline = std::make_unique<Pipeline>(bench::swing_pipeline_config(rate_hz));
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(pipeline->process(pairs[k]));
    if (++k == pairs.size()) {
      state.PauseTiming();
      pipeline = std::make_unique<Pipeline>(bench::swing_pipeline_config(rate_hz));
      k = 0;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PipelinePerPair)->Arg(100)->Arg(1000)->Unit(benchmark::kNanosecond);

service::PublishedSample typical_sample() {
  service::PublishedSample s;
  s.seq = 123456;
  s.t_mono_ns = 98'765'432'100'000;
  s.omega = 0.731234567891234;
  s.sigma = 0.00812345678912;
  s.omega_c = 0.729876543219876;
  s.omega_t = 0.733456789123456;
  s.alpha = -1.23456789012345;
  s.gyro = {{{0.0012345, 0.7301234, -0.0023456}, {0.0023456, 0.7298765, 0.0012345}}};
  s.raw_accel = {{{-1.2345678, 0.0123456, 9.7654321}, {-1.5432198, 0.0234567, 9.6543219}}};
  s.raw_gyro = s.gyro;
  s.temperature_c = {31.25, 30.75};
  s.read_done_ns = {s.t_mono_ns + 1'200'000, s.t_mono_ns + 1'650'000};
  s.counts = {
      {{-1031, 10, 8152, -2340, 10, 5981, -19, 0}, {-1288, 20, 8060, -2510, 19, 5978, 10, 0}}};
  s.flags = kFlagSynced | kFlagCalibrated | kFlagConverged;
  s.raw_valid = true;
  return s;
}

/// The server encodes each pair once and closes the message per client:
/// this is the per-pair part, with and without the raw pair.
void BM_EncodeOmega(benchmark::State& state) {
  const bool raw = state.range(0) != 0;
  const service::PublishedSample sample = typical_sample();
  fmt::memory_buffer out;
  std::size_t bytes = 0;
  for (auto _ : state) {
    out.clear();
    service::encode_omega_open(sample, 1'700'000'000'000'000'000, raw, out);
    service::close_message(out, 0);
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EncodeOmega)->Arg(0)->Arg(1)->ArgName("raw");

/// What each further watching client costs per message, as Server::deliver
/// and the flush after it do it: close the shared encoding with the client's
/// own tail, queue both parts, write them out. The write goes to /dev/null:
/// a socket's write costs more, which omega_latency_bench measures end to end.
void BM_DeliverPerClient(benchmark::State& state) {
  const service::PublishedSample sample = typical_sample();
  fmt::memory_buffer open;
  service::encode_omega_open(sample, 1'700'000'000'000'000'000, false, open);
  service::ByteQueue queue(256 * 1024);
  const int sink = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  if (sink < 0) {
    state.SkipWithError("cannot open /dev/null");
    return;
  }
  for (auto _ : state) {
    fmt::memory_buffer tail;
    service::close_message(tail, 0);
    queue.push(std::string_view(open.data(), open.size()));
    queue.push(std::string_view(tail.data(), tail.size()));
    benchmark::DoNotOptimize(queue.flush_to(sink));
  }
  ::close(sink);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DeliverPerClient);

}  // namespace

BENCHMARK_MAIN();

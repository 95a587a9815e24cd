// End to end on the simulated sensors: omegad started as a child on
// config/sim.toml at a given pair rate, N clients watching every pair, and
// per run:
//  - latency from each pair's tick (its t_mono_ns, CLOCK_MONOTONIC) to the
//    moment a client has read its OMEGA line: p50, p99, max; and, for client
//    0 (which watches with the raw pair), from the end of the pair's second
//    read (read_done_ns) to the same moment: the software's share;
//  - the sampling thread's period jitter, as cyclictest reports it: how far
//    each tick-to-tick interval is from the period (p50, p99, max);
//  - the daemon's CPU use over the run (utime + stime from /proc, in % of
//    one core), its resident size before any client and at the end, and
//    the messages each client lost;
//  - the sampling thread's wake-ups (its context switches, voluntary and
//    not, from /proc/PID/task/TID/status), per pair.
// --mode fifo runs config/sim-1khz.toml's FIFO path instead: every sample
// of sensor 1 a pair, both FIFOs drained every --read-period-ms; a pair's
// t_mono_ns is then its samples' instant, so the latency is from the sample.
// The clients live in this process, on one epoll thread. On a two-core
// machine they compete with the daemon for the CPU: the figures are an upper
// bound on what a dedicated Pi core would show. docs/performance.md.
//
// Usage: omega_latency_bench [--rate HZ] [--clients N] [--seconds S]
//                            [--trigger timer|gpio-out] [--bus-khz K]
//                            [--sched-fifo] [--omegad PATH]
//                            [--mode strobe|fifo] [--read-period-ms P]
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <toml++/toml.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace {

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Options {
  int rate_hz = 1000;
  int clients = 16;
  double seconds = 10.0;
  std::string trigger = "timer";
  int bus_khz = 400;
  bool sched_fifo = false;
  std::string omegad = OMEGAD_BINARY;
  std::string mode = "strobe";
  double read_period_ms = 5.0;
};

/// Context switches of the daemon's thread named `name` (its wake-ups: a
/// thread that sleeps and wakes switches out once per sleep), -1 if none.
long long thread_switches(pid_t pid, const std::string& name) {
  std::error_code ec;
  const std::string task = "/proc/" + std::to_string(pid) + "/task";
  for (auto it = std::filesystem::directory_iterator(task, ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    std::ifstream comm(it->path() / "comm");
    std::string thread_name;
    std::getline(comm, thread_name);
    if (thread_name != name) continue;
    std::ifstream in(it->path() / "status");
    long long total = 0;
    for (std::string line; std::getline(in, line);) {
      if (line.find("ctxt_switches:") != std::string::npos) {
        total += std::strtoll(line.c_str() + line.find(':') + 1, nullptr, 10);
      }
    }
    return total;
  }
  return -1;
}

/// The daemon's CPU time (utime + stime, clock ticks) from /proc/PID/stat.
double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t close = text.rfind(')');
  if (close == std::string::npos) return 0.0;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  unsigned long long utime = 0;
  unsigned long long stime = 0;
  for (int i = 3; fields >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) {
      stime = std::stoull(field);
      break;
    }
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

long rss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return -1;
}

/// Open file descriptors of a process: a leak shows as growth over a run.
long open_fds(pid_t pid) {
  std::error_code ec;
  long n = 0;
  for (auto it = std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    ++n;
  }
  return ec ? -1 : n;
}

int connect_to(const std::string& path) {
  const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
  if (connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

bool send_all(int fd, const std::string& text) {
  return write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
}

/// The daemon's own counts, from one STATUS on a fresh connection.
struct DaemonCounts {
  std::int64_t ticks = -1, pairs = -1, missed_ticks = -1, overruns = -1, messages_dropped = -1;
};

std::int64_t number_after(const std::string& text, const char* key);

/// Sends one request on a fresh connection and returns the first whole line
/// of `cls` from the reply ("" if none came within timeout_s).
std::string request_line(const std::string& socket, const char* request, const char* cls,
                         long timeout_s) {
  const int fd = connect_to(socket);
  if (fd < 0) return {};
  send_all(fd, request);
  const std::string marker = std::string("\"class\":\"") + cls + "\"";
  std::string got;
  std::string line;
  char buf[8192];
  timeval tv{timeout_s, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  for (ssize_t n; line.empty() && (n = read(fd, buf, sizeof buf)) > 0;) {
    got.append(buf, static_cast<std::size_t>(n));
    const std::size_t at = got.find(marker);
    const std::size_t end = at == std::string::npos ? at : got.find('\n', at);
    if (end != std::string::npos) line = got.substr(at, end - at);
  }
  close(fd);
  return line;
}

DaemonCounts daemon_counts(const std::string& socket) {
  DaemonCounts c;
  const std::string status = request_line(socket, "{\"cmd\":\"status\"}\n", "STATUS", 2);
  if (status.empty()) return c;
  c.ticks = number_after(status, "\"ticks\":");
  c.pairs = number_after(status, "\"pairs\":");
  c.missed_ticks = number_after(status, "\"missed_ticks\":");
  c.overruns = number_after(status, "\"overruns\":");
  c.messages_dropped = number_after(status, "\"messages_dropped\":");
  return c;
}

/// Waits until omegad answers a get with an OMEGA (its first estimate).
bool wait_ready(const std::string& socket, pid_t pid, double timeout_s) {
  const std::int64_t until = mono_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  while (mono_ns() < until) {
    if (waitpid(pid, nullptr, WNOHANG) == pid) return false;
    if (!request_line(socket, "{\"cmd\":\"get\"}\n", "OMEGA", 1).empty()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

std::int64_t number_after(const std::string& line, const char* key) {
  const std::size_t at = line.find(key);
  if (at == std::string::npos) return -1;
  return std::strtoll(line.c_str() + at + std::strlen(key), nullptr, 10);
}

struct Percentiles {
  double p50 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
};

Percentiles percentiles(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  };
  return {at(0.50), at(0.99), v.back()};
}

struct Client {
  int fd = -1;
  std::string buffer;
  std::int64_t last_seq = -1;
  std::int64_t last_tick = -1;
  std::uint64_t received = 0;
  std::uint64_t lost = 0;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app("omegad end to end: latency, jitter, CPU and memory with N watching clients");
  app.add_option("--rate", o.rate_hz, "pairs per second")->check(CLI::Range(1, 2000));
  app.add_option("--clients", o.clients, "watching clients")->check(CLI::Range(1, 1000));
  app.add_option("--seconds", o.seconds, "measured time")->check(CLI::PositiveNumber);
  app.add_option("--trigger", o.trigger, "timer (no FSYNC proof) or gpio-out")
      ->check(CLI::IsMember({"timer", "gpio-out"}));
  app.add_option("--bus-khz", o.bus_khz, "the simulated bus's speed (the MPU-9150's limit is 400)")
      ->check(CLI::Range(10, 1000));
  app.add_flag("--sched-fifo", o.sched_fifo, "[realtime] sched_fifo = true (needs CAP_SYS_NICE)");
  app.add_option("--omegad", o.omegad, "the omegad binary");
  app.add_option("--mode", o.mode, "strobe (one strobe and two reads per pair) or fifo")
      ->check(CLI::IsMember({"strobe", "fifo"}));
  app.add_option("--read-period-ms", o.read_period_ms, "fifo: how often the FIFOs are drained")
      ->check(CLI::Range(1.0, 50.0));
  CLI11_PARSE(app, argc, argv);

  char pattern[] = "/tmp/omega-latency-XXXXXX";
  if (mkdtemp(pattern) == nullptr) {
    std::perror("mkdtemp");
    return 1;
  }
  const std::filesystem::path dir(pattern);
  const std::string socket = (dir / "omegad.sock").string();
  const bool fifo = o.mode == "fifo";
  toml::table config = toml::parse_file(std::string(OMEGA_SOURCE_DIR) +
                                        (fifo ? "/config/sim-1khz.toml" : "/config/sim.toml"));
  if (fifo) {
    // Every sample of sensor 1 is a pair: the chips run at the pair rate.
    config["sensors"].as_table()->insert_or_assign("sample_rate_hz", o.rate_hz);
    config["sampling"].as_table()->insert_or_assign("read_period_ms", o.read_period_ms);
    if (o.trigger == "timer") o.trigger = "gpio-out";  // the FIFO mode needs strobes
  }
  config["sampling"].as_table()->insert_or_assign("rate_hz", o.rate_hz);
  config["output"].as_table()->insert_or_assign("max_rate_hz", o.rate_hz);
  config["trigger"].as_table()->insert_or_assign("mode", o.trigger);
  config["server"].as_table()->insert_or_assign("max_clients", std::max(64, o.clients + 4));
  config["log"].as_table()->insert_or_assign("level", "warn");
  config["sensors"].as_table()->insert_or_assign("bus_khz", o.bus_khz);
  config["realtime"].as_table()->insert_or_assign("sched_fifo", o.sched_fifo);
  const std::string config_path = (dir / "omegad.toml").string();
  std::ofstream(config_path) << config;

  const std::string log_path = (dir / "omegad.log").string();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<std::string> args = {o.omegad,   "--config", config_path,
                                   "--socket", socket,     "--foreground"};
  if (geteuid() == 0) args.push_back("--allow-root");  // a benchmark touches no hardware
  std::vector<char*> argv_spawn;
  for (auto& a : args) argv_spawn.push_back(a.data());
  argv_spawn.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, o.omegad.c_str(), &actions, nullptr, argv_spawn.data(), environ) != 0) {
    std::fprintf(stderr, "cannot start %s\n", o.omegad.c_str());
    return 1;
  }
  posix_spawn_file_actions_destroy(&actions);
  const auto fail = [&](const char* why) {
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    std::ifstream log(log_path);
    std::fprintf(stderr, "%s; omegad's log:\n%s\n", why,
                 std::string((std::istreambuf_iterator<char>(log)), {}).c_str());
    std::filesystem::remove_all(dir);
    return 1;
  };
  if (!wait_ready(socket, pid, 30.0)) return fail("omegad did not become ready");
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const long rss_idle = rss_kib(pid);

  const int epoll_fd = epoll_create1(EPOLL_CLOEXEC);
  std::vector<Client> clients(static_cast<std::size_t>(o.clients));
  for (std::size_t i = 0; i < clients.size(); ++i) {
    clients[i].fd = connect_to(socket);
    if (clients[i].fd < 0) return fail("a client could not connect");
    // Client 0 asks for the raw pair too: its read_done_ns marks when the
    // bus work ended, which splits the latency into bus and software.
    send_all(clients[i].fd,
             i == 0 ? "{\"cmd\":\"watch\",\"raw\":true}\n" : "{\"cmd\":\"watch\"}\n");
    fcntl(clients[i].fd, F_SETFL, O_NONBLOCK);
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u64 = i;
    epoll_ctl(epoll_fd, EPOLL_CTL_ADD, clients[i].fd, &ev);
  }

  // One second to settle, then the measured span.
  const std::int64_t start = mono_ns() + 1'000'000'000;
  const std::int64_t end = start + static_cast<std::int64_t>(o.seconds * 1e9);
  double cpu_start = -1.0;
  long long switches_start = -1;
  long rss_start = -1;
  long fds_start = -1;
  DaemonCounts counts_start;
  std::vector<double> latency_us;
  std::vector<double> jitter_us;
  std::vector<double> software_us;  ///< second read done -> client 0 has the line
  const double period_ns = 1e9 / o.rate_hz;
  latency_us.reserve(static_cast<std::size_t>(o.seconds * o.rate_hz * o.clients + 1024));
  std::vector<epoll_event> events(static_cast<std::size_t>(o.clients));
  char buf[65536];
  for (std::int64_t now = mono_ns(); now < end; now = mono_ns()) {
    if (cpu_start < 0.0 && now >= start) {
      cpu_start = cpu_seconds(pid);
      switches_start = thread_switches(pid, "omegad-sampler");
      rss_start = rss_kib(pid);
      fds_start = open_fds(pid);
      counts_start = daemon_counts(socket);
    }
    const int n = epoll_wait(epoll_fd, events.data(), static_cast<int>(events.size()), 100);
    for (int e = 0; e < n; ++e) {
      Client& c = clients[events[static_cast<std::size_t>(e)].data.u64];
      for (ssize_t got; (got = read(c.fd, buf, sizeof buf)) > 0;) {
        c.buffer.append(buf, static_cast<std::size_t>(got));
      }
      const std::int64_t read_at = mono_ns();
      std::size_t from = 0;
      for (std::size_t nl; (nl = c.buffer.find('\n', from)) != std::string::npos; from = nl + 1) {
        const std::string line = c.buffer.substr(from, nl - from);
        if (line.find("\"class\":\"OMEGA\"") == std::string::npos) continue;
        const std::int64_t seq = number_after(line, "\"seq\":");
        const std::int64_t tick = number_after(line, "\"t_mono_ns\":");
        if (read_at >= start) {
          ++c.received;
          latency_us.push_back(static_cast<double>(read_at - tick) / 1e3);
          if (c.last_seq >= 0 && seq > c.last_seq + 1) {
            c.lost += static_cast<std::uint64_t>(seq - c.last_seq - 1);
          }
          // The tick intervals are the daemon's, the same for every client.
          if (&c == &clients.front()) {
            if (c.last_seq >= 0 && seq == c.last_seq + 1) {
              jitter_us.push_back(std::abs(static_cast<double>(tick - c.last_tick) - period_ns) /
                                  1e3);
            }
            const std::size_t done = line.find("\"read_done_ns\":[");
            if (done != std::string::npos) {
              const char* second = std::strchr(line.c_str() + done, ',');
              if (second != nullptr) {
                const std::int64_t read_done = std::strtoll(second + 1, nullptr, 10);
                software_us.push_back(static_cast<double>(read_at - read_done) / 1e3);
              }
            }
          }
        }
        c.last_seq = seq;
        c.last_tick = tick;
      }
      c.buffer.erase(0, from);
    }
  }
  const double cpu_used = cpu_seconds(pid) - cpu_start;
  const long long switches = thread_switches(pid, "omegad-sampler") - switches_start;
  const long rss_clients = rss_kib(pid);
  const long fds_end = open_fds(pid);
  const DaemonCounts counts_end = daemon_counts(socket);
  std::uint64_t received = 0;
  std::uint64_t lost = 0;
  for (Client& c : clients) {
    received += c.received;
    lost += c.lost;
    close(c.fd);
  }
  close(epoll_fd);
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  std::filesystem::remove_all(dir);

  const Percentiles latency = percentiles(latency_us);
  const Percentiles jitter = percentiles(jitter_us);
  const Percentiles software = percentiles(software_us);
  const double pairs_measured = static_cast<double>(counts_end.pairs - counts_start.pairs);
  std::printf("%s mode: the sampling thread woke %.3f times per pair (%lld in %.0f pairs)\n",
              o.mode.c_str(), static_cast<double>(switches) / pairs_measured, switches,
              pairs_measured);
  std::printf(
      "rate %d Hz, %s trigger, %d kHz bus%s, %d clients, %.0f s: latency p50 %.0f us, p99 %.0f us, "
      "max %.0f us; "
      "after the reads p50 %.0f us, p99 %.0f us, max %.0f us; period jitter p50 %.0f us, p99 %.0f "
      "us, max %.0f us; CPU %.1f %% of one core; RSS %ld KiB "
      "idle, %ld KiB with the clients; %llu messages, %llu lost\n",
      o.rate_hz, o.trigger.c_str(), o.bus_khz, o.sched_fifo ? ", SCHED_FIFO" : "", o.clients,
      o.seconds, latency.p50, latency.p99, latency.max, software.p50, software.p99, software.max,
      jitter.p50, jitter.p99, jitter.max, 100.0 * cpu_used / o.seconds, rss_idle, rss_clients,
      static_cast<unsigned long long>(received), static_cast<unsigned long long>(lost));
  // The soak figures (docs/reliability.md): over the measured span.
  std::printf(
      "over the span: %lld ticks, %lld pairs, %lld ticks lost, %lld overruns (deadline misses), "
      "%lld messages dropped by the server; RSS %ld KiB at its start, %ld KiB at its end; "
      "%ld open fds at its start, %ld at its end\n",
      static_cast<long long>(counts_end.ticks - counts_start.ticks),
      static_cast<long long>(counts_end.pairs - counts_start.pairs),
      static_cast<long long>(counts_end.missed_ticks - counts_start.missed_ticks),
      static_cast<long long>(counts_end.overruns - counts_start.overruns),
      static_cast<long long>(counts_end.messages_dropped - counts_start.messages_dropped),
      rss_start, rss_clients, fds_start, fds_end);
  const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (!clean) std::fprintf(stderr, "omegad did not stop cleanly (status %d)\n", status);
  return clean ? 0 : 1;
}

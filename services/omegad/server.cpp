#include "omegad/server.hpp"

#include <poll.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <utility>

namespace omega::service {
namespace {

/// A reply of class `cls` carrying `fields` ("class" first, as every
/// message has it).
nlohmann::ordered_json classed(std::string_view cls, const nlohmann::ordered_json& fields) {
  nlohmann::ordered_json message;
  message["class"] = cls;
  for (const auto& [key, value] : fields.items()) message[key] = value;
  return message;
}

constexpr std::uint64_t kStopId = 1;
constexpr std::uint64_t kListenId = 2;
constexpr std::uint64_t kExtraBase = 16;
constexpr std::uint64_t kClientBase = std::uint64_t{1} << 32;
constexpr std::size_t kReadChunk = 16 * 1024;
/// Bytes read from one client per wake-up, so a flood cannot starve the others.
constexpr std::size_t kReadBudget = 256 * 1024;

MonoNs clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<MonoNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

[[noreturn]] void fail_errno(std::string_view what) {
  throw std::runtime_error(fmt::format("{}: {}", what, std::strerror(errno)));
}

}  // namespace

struct Server::Client {
  Client(std::uint64_t id_, UniqueFd fd_, std::size_t queue_bytes)
      : id(id_), fd(std::move(fd_)), out(queue_bytes) {}

  std::uint64_t id;
  UniqueFd fd;
  std::string label;
  std::string input;
  bool discarding = false;  ///< inside an oversized line: skip to its newline
  ByteQueue out;
  bool watching = false;
  bool raw = false;
  MonoNs period_ns = 0;  ///< between messages; 0 = every pair
  MonoNs due_ns = 0;     ///< the next message goes with the first pair at or after this
  bool due_set = false;
  std::uint64_t dropped_unreported = 0;
  std::uint64_t dropped_total = 0;
  bool full = false;
  MonoNs full_since = 0;
  int consecutive_errors = 0;
  MonoNs window_start = 0;
  int requests_in_window = 0;
  bool read_closed = false;  ///< the peer shut down its sending side
  bool want_write = false;   ///< EPOLLOUT is armed
  bool closed = false;
};

Server::Server(ServerOptions options, const Publisher& publisher, StatusFn status,
               std::shared_ptr<spdlog::logger> logger)
    : options_(std::move(options)),
      publisher_(publisher),
      status_(std::move(status)),
      log_(std::move(logger)),
      repeats_(options_.repeat_log_interval_ns) {
  epoll_fd_.reset(epoll_create1(EPOLL_CLOEXEC));
  if (!epoll_fd_) fail_errno("epoll_create1");
  stop_fd_.reset(eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!stop_fd_) fail_errno("eventfd");
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.u64 = kStopId;
  if (epoll_ctl(epoll_fd_.get(), EPOLL_CTL_ADD, stop_fd_.get(), &ev) != 0) fail_errno("epoll_ctl");
}

Server::~Server() = default;

void Server::listen_on(int fd) {
  listen_fd_.reset(fd);
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.u64 = kListenId;
  if (epoll_ctl(epoll_fd_.get(), EPOLL_CTL_ADD, fd, &ev) != 0) fail_errno("epoll_ctl(listener)");
}

void Server::add_fd(int fd, std::function<void()> on_readable) {
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.u64 = kExtraBase + extra_fds_.size();
  if (epoll_ctl(epoll_fd_.get(), EPOLL_CTL_ADD, fd, &ev) != 0) fail_errno("epoll_ctl(extra fd)");
  extra_fds_.emplace_back(fd, std::move(on_readable));
}

void Server::every(MonoNs period, TimerFn fn) {
  timers_.push_back(Timer{period, clock_ns(CLOCK_MONOTONIC) + period, std::move(fn)});
}

void Server::stop() noexcept {
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(stop_fd_.get(), &one, sizeof one);
}

void Server::run() {
  std::array<epoll_event, 64> events{};
  MonoNs next_drain = clock_ns(CLOCK_MONOTONIC);
  bool stopping = false;
  while (!stopping) {
    MonoNs now = clock_ns(CLOCK_MONOTONIC);
    MonoNs deadline = next_drain;
    for (const auto& timer : timers_) deadline = std::min(deadline, timer.next);
    const MonoNs wait_ns = std::max<MonoNs>(0, deadline - now);
    const int timeout_ms = static_cast<int>((wait_ns + 999'999) / 1'000'000);
    const int n =
        epoll_wait(epoll_fd_.get(), events.data(), static_cast<int>(events.size()), timeout_ms);
    if (n < 0 && errno != EINTR) fail_errno("epoll_wait");
    for (int i = 0; i < n; ++i) {
      const std::uint64_t id = events[static_cast<std::size_t>(i)].data.u64;
      const std::uint32_t mask = events[static_cast<std::size_t>(i)].events;
      if (id == kStopId) {
        stopping = true;
      } else if (id == kListenId) {
        accept_clients();
      } else if (id >= kClientBase) {
        const auto it = clients_.find(id);
        if (it != clients_.end() && !it->second->closed) on_client_event(*it->second, mask);
      } else if (id >= kExtraBase && id - kExtraBase < extra_fds_.size()) {
        extra_fds_[id - kExtraBase].second();
      }
    }
    now = clock_ns(CLOCK_MONOTONIC);
    if (now >= next_drain) {
      drain_publisher(now);
      check_stalls(now);
      next_drain += options_.drain_period_ns;
      if (next_drain <= now) next_drain = now + options_.drain_period_ns;
    }
    for (auto& timer : timers_) {
      if (now < timer.next) continue;
      timer.fn(now);
      timer.next += timer.period;
      if (timer.next <= now) timer.next = now + timer.period;
    }
    reap_closed();
  }
  for (auto& [id, client] : clients_) {
    if (!client->closed) {
      client->out.flush_to(client->fd.get());
      client->fd.reset();
      client->closed = true;
    }
  }
  clients_.clear();
}

void Server::accept_clients() {
  for (;;) {
    UniqueFd fd(accept4(listen_fd_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
    if (!fd) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) {
        std::uint64_t suppressed = 0;
        if (repeats_.allow("accept", clock_ns(CLOCK_MONOTONIC), suppressed)) {
          log_->error("accept on the client socket failed: {} ({} more suppressed){}",
                      std::strerror(errno), suppressed,
                      errno == EMFILE ? "; raise LimitNOFILE= or lower server.max_clients" : "");
        }
      }
      return;
    }
    count_clients();
    if (stats_.connected >= options_.max_clients) settle_hung_up();
    if (stats_.connected >= options_.max_clients) {
      refuse(std::move(fd));
      continue;
    }
    auto client = std::make_unique<Client>(kClientBase + next_client_id_++, std::move(fd),
                                           options_.queue_bytes);
    ucred cred{};
    socklen_t len = sizeof cred;
    if (getsockopt(client->fd.get(), SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0) {
      client->label =
          fmt::format("client {} (pid {}, uid {})", client->id - kClientBase, cred.pid, cred.uid);
    } else {
      client->label = fmt::format("client {}", client->id - kClientBase);
    }
    epoll_event ev{};
    ev.events = EPOLLIN | EPOLLRDHUP;
    ev.data.u64 = client->id;
    if (epoll_ctl(epoll_fd_.get(), EPOLL_CTL_ADD, client->fd.get(), &ev) != 0) {
      log_->error("cannot serve {}: epoll_ctl: {}", client->label, std::strerror(errno));
      continue;  // the client goes, and its descriptor with it
    }
    ++stats_.accepted;
    log_->info("{} connected", client->label);
    Client& c = *client;
    clients_.emplace(c.id, std::move(client));
    reply(c, encode_version(options_.release));
    flush(c);
  }
}

void Server::settle_hung_up() {
  // Clients that hung up since the last epoll round still count until their
  // event is handled: a burst of short connections would refuse newcomers
  // for places already free. Their remaining requests are answered as usual.
  for (auto& [id, client] : clients_) {
    if (client->closed) continue;
    pollfd p{client->fd.get(), POLLRDHUP, 0};
    if (::poll(&p, 1, 0) == 1 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR)) != 0) {
      on_client_event(
          *client, EPOLLIN | EPOLLRDHUP | ((p.revents & (POLLHUP | POLLERR)) != 0 ? EPOLLHUP : 0u));
    }
  }
  count_clients();
}

void Server::refuse(UniqueFd fd) {
  ++stats_.refused;
  const std::string message = encode_error(
      fmt::format("too many clients: {} connected, server.max_clients = {}; try again later or "
                  "raise server.max_clients",
                  options_.max_clients, options_.max_clients));
  [[maybe_unused]] const ssize_t n = send(fd.get(), message.data(), message.size(), MSG_NOSIGNAL);
  std::uint64_t suppressed = 0;
  if (repeats_.allow("refused", clock_ns(CLOCK_MONOTONIC), suppressed)) {
    log_->warn("refused a client: server.max_clients = {} reached ({} more refusals suppressed)",
               options_.max_clients, suppressed);
  }
}

void Server::on_client_event(Client& client, std::uint32_t events) {
  if ((events & EPOLLIN) != 0 || (events & EPOLLRDHUP) != 0) read_requests(client);
  if (client.closed) return;
  if ((events & EPOLLOUT) != 0) flush(client);
  if (client.closed) return;
  if ((events & (EPOLLERR | EPOLLHUP)) != 0) close_client(client, "hung up");
}

void Server::read_requests(Client& client) {
  std::array<char, kReadChunk> buffer;
  std::size_t budget = kReadBudget;
  while (budget > 0 && !client.closed && !client.read_closed) {
    const ssize_t n = ::read(client.fd.get(), buffer.data(), buffer.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      close_client(client, fmt::format("read failed: {}", std::strerror(errno)));
      return;
    }
    if (n == 0) {
      // Half-closed: a watcher may still be reading; anyone else is done
      // once their replies are out.
      client.read_closed = true;
      update_interest(client);
      break;
    }
    budget -= std::min(budget, static_cast<std::size_t>(n));
    std::string_view chunk(buffer.data(), static_cast<std::size_t>(n));
    while (!chunk.empty() && !client.closed) {
      const std::size_t newline = chunk.find('\n');
      const std::string_view part = chunk.substr(0, newline);
      if (client.discarding) {
        if (newline != std::string_view::npos) client.discarding = false;
      } else if (client.input.size() + part.size() > kMaxRequestBytes) {
        client.input.clear();
        client.discarding = newline == std::string_view::npos;
        bad_request(client, fmt::format("request longer than {} bytes, ignored; a request is one "
                                        "JSON object on one line, e.g. {{\"cmd\":\"status\"}}",
                                        kMaxRequestBytes));
      } else if (newline == std::string_view::npos) {
        client.input.append(part);
      } else {
        client.input.append(part);
        std::string line = std::move(client.input);
        client.input.clear();
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.find_first_not_of(" \t") != std::string::npos) handle_line(client, line);
      }
      chunk = newline == std::string_view::npos ? std::string_view{} : chunk.substr(newline + 1);
    }
  }
  if (client.closed) return;
  flush(client);
  if (!client.closed && client.read_closed && !client.watching && client.out.empty()) {
    close_client(client, "closed its connection");
  }
}

void Server::handle_line(Client& client, std::string_view line) {
  const MonoNs now = clock_ns(CLOCK_MONOTONIC);
  if (now - client.window_start >= kNsPerSecond) {
    client.window_start = now;
    client.requests_in_window = 0;
  }
  if (++client.requests_in_window > options_.max_requests_per_second) {
    ++stats_.dropped_flooding;
    reply(client, encode_error(fmt::format("more than {} requests in one second; closing",
                                           options_.max_requests_per_second)));
    client.out.flush_to(client.fd.get());
    close_client(client, "flooded requests");
    return;
  }
  const RequestParse parsed = parse_request(line, options_.max_rate_hz);
  if (!parsed.request) {
    bad_request(client, parsed.error);
    return;
  }
  client.consecutive_errors = 0;
  handle_request(client, *parsed.request);
}

void Server::bad_request(Client& client, std::string_view message) {
  ++stats_.bad_requests;
  reply(client, encode_error(message));
  if (client.closed) return;
  if (++client.consecutive_errors >= options_.max_consecutive_errors) {
    ++stats_.dropped_flooding;
    reply(client, encode_error(
                      fmt::format("{} bad requests in a row; closing", client.consecutive_errors)));
    client.out.flush_to(client.fd.get());
    close_client(client, "sent too many bad requests");
  }
}

void Server::handle_request(Client& client, const Request& request) {
  switch (request.kind) {
    case Request::Kind::kVersion: reply(client, encode_version(options_.release)); return;
    case Request::Kind::kStatus: reply(client, status_message()); return;
    case Request::Kind::kGet: {
      PublishedSample sample;
      if (!publisher_.latest(sample)) {
        reply(client, encode_error("no estimate yet: the sensors are still starting; retry in "
                                   "a moment"));
        return;
      }
      fmt::memory_buffer message;
      encode_omega_open(sample, clock_ns(CLOCK_REALTIME) - clock_ns(CLOCK_MONOTONIC), false,
                        message);
      close_message(message, 0);
      reply(client, std::string_view(message.data(), message.size()));
      return;
    }
    case Request::Kind::kWatch: {
      const double rate = request.rate_hz.value_or(options_.sample_rate_hz);
      client.watching = true;
      client.raw = request.raw;
      client.period_ns =
          rate >= options_.sample_rate_hz ? 0 : static_cast<MonoNs>(std::llround(1e9 / rate));
      client.due_set = false;  // the next pair is sent at once
      reply(client,
            protocol::encode(protocol::Watch{.enable = true,
                                             .rate_hz = std::min(rate, options_.sample_rate_hz),
                                             .raw = request.raw}));
      return;
    }
    case Request::Kind::kUnwatch:
      client.watching = false;
      reply(client, protocol::encode(protocol::Watch{}));
      return;
    case Request::Kind::kReload: reload(client); return;
  }
}

void Server::reply(Client& client, std::string_view message) {
  if (client.closed) return;
  if (!client.out.push(message)) {
    ++stats_.dropped_flooding;
    close_client(client, "sends requests but does not read the replies");
  }
}

void Server::flush(Client& client) {
  if (client.closed) return;
  if (client.out.flush_to(client.fd.get()) < 0) {
    close_client(client, fmt::format("write failed: {}", std::strerror(errno)));
    return;
  }
  if (client.read_closed && !client.watching && client.out.empty()) {
    close_client(client, "closed its connection");
    return;
  }
  update_interest(client);
}

void Server::update_interest(Client& client) {
  const bool want_write = !client.out.empty();
  epoll_event ev{};
  ev.events = (client.read_closed ? 0u : (EPOLLIN | EPOLLRDHUP)) | (want_write ? EPOLLOUT : 0u);
  ev.data.u64 = client.id;
  epoll_ctl(epoll_fd_.get(), EPOLL_CTL_MOD, client.fd.get(), &ev);
  client.want_write = want_write;
}

void Server::drain_now() {
  drain_publisher(clock_ns(CLOCK_MONOTONIC));
}

void Server::drain_publisher(MonoNs now) {
  const std::uint64_t published = publisher_.published();
  if (!cursor_set_) {
    cursor_ = published;  // watchers get pairs from their watch onwards, not history
    cursor_set_ = true;
  }
  if (published - cursor_ > Publisher::kCapacity) {
    const std::uint64_t lost = published - cursor_ - Publisher::kCapacity;
    stats_.history_lost += lost;
    cursor_ += lost;
    std::uint64_t suppressed = 0;
    if (repeats_.allow("history", now, suppressed)) {
      log_->warn(
          "the server fell {} pairs behind the sampler and skipped them ({} more "
          "suppressed); the machine is overloaded",
          lost, suppressed);
    }
  }
  bool any_watcher = false;
  for (const auto& [id, client] : clients_)
    any_watcher = any_watcher || (client->watching && !client->closed);
  if (!any_watcher) {
    cursor_ = published;
    return;
  }
  const MonoNs realtime_offset = clock_ns(CLOCK_REALTIME) - now;
  PublishedSample sample;
  for (; cursor_ < published; ++cursor_) {
    if (publisher_.read(cursor_, sample) != RingRead::kOk) {
      ++stats_.history_lost;
      continue;
    }
    bool plain_ready = false;
    bool raw_ready = false;
    for (auto& [id, c] : clients_) {
      Client& client = *c;
      if (!client.watching || client.closed) continue;
      if (!due_rate(client, sample.t_mono_ns)) continue;
      fmt::memory_buffer& open = client.raw ? raw_ : plain_;
      bool& ready = client.raw ? raw_ready : plain_ready;
      if (!ready) {
        open.clear();
        encode_omega_open(sample, realtime_offset, client.raw, open);
        ready = true;
      }
      if (client.out.free_space() < open.size() + 32) {
        // Full: hand what is queued to the socket's own buffer first.
        if (client.out.flush_to(client.fd.get()) < 0) {
          close_client(client, fmt::format("write failed: {}", std::strerror(errno)));
          continue;
        }
      }
      if (client.out.free_space() < open.size() + 32) {
        ++client.dropped_unreported;
        ++client.dropped_total;
        ++stats_.messages_dropped;
        if (!client.full) {
          client.full = true;
          client.full_since = now;
        }
        continue;
      }
      deliver(client, open);
    }
  }
  for (auto& [id, client] : clients_) {
    if (client->watching && !client->closed && !client->out.empty()) flush(*client);
  }
}

bool Server::due_rate(Client& client, MonoNs t) const {
  if (client.period_ns == 0) return true;
  // Decimated by time, on a grid anchored half a pair period before the
  // first pair: R messages per second whatever ticks were missed, and evenly
  // spaced when R divides the pair rate, despite wake-up jitter.
  const auto half_pair = static_cast<MonoNs>(5e8 / options_.sample_rate_hz);
  if (!client.due_set) {
    client.due_ns = t - half_pair;
    client.due_set = true;
  }
  if (t < client.due_ns) return false;
  client.due_ns += client.period_ns;
  if (client.due_ns <= t - client.period_ns) client.due_ns = t - half_pair + client.period_ns;
  return true;
}

void Server::deliver(Client& client, const fmt::memory_buffer& open) {
  fmt::memory_buffer tail;
  close_message(tail, client.dropped_unreported);
  client.out.push(std::string_view(open.data(), open.size()));
  client.out.push(std::string_view(tail.data(), tail.size()));
  client.dropped_unreported = 0;
  client.full = false;
  ++stats_.messages_sent;
}

void Server::check_stalls(MonoNs now) {
  for (auto& [id, client] : clients_) {
    if (client->closed || !client->full || now - client->full_since < options_.stall_timeout_ns) {
      continue;
    }
    ++stats_.dropped_stalled;
    close_client(
        *client,
        fmt::format("stalled: its output queue stayed full for {:.1f} s ({} messages "
                    "lost)",
                    static_cast<double>(now - client->full_since) / 1e9, client->dropped_total));
  }
}

void Server::close_client(Client& client, std::string_view why) {
  if (client.closed) return;
  epoll_ctl(epoll_fd_.get(), EPOLL_CTL_DEL, client.fd.get(), nullptr);
  client.fd.reset();
  client.closed = true;
  log_->info("{} disconnected: {}", client.label, why);
}

void Server::reap_closed() {
  std::erase_if(clients_, [](const auto& entry) { return entry.second->closed; });
  count_clients();
}

void Server::count_clients() {
  stats_.connected = 0;
  stats_.watching = 0;
  for (const auto& [id, client] : clients_) {
    if (client->closed) continue;
    ++stats_.connected;
    if (client->watching) ++stats_.watching;
  }
}

void Server::reload(Client& client) {
  if (!reload_) {
    reply(client, encode_error("this server has nothing to reload"));
    return;
  }
  const MonoNs now = clock_ns(CLOCK_MONOTONIC);
  if (last_reload_ns_ && now - *last_reload_ns_ < kMinReloadIntervalNs) {
    reply(client, encode_error(fmt::format(
                      "a reload was done {} ms ago; ask again in a second (at most one reload "
                      "per second)",
                      (now - *last_reload_ns_) / 1'000'000)));
    return;
  }
  last_reload_ns_ = now;
  log_->info("{} asked for a reload", client.label);
  reply(client, classed("RELOAD", reload_()).dump() + "\n");
}

std::string Server::status_message() {
  nlohmann::ordered_json message =
      classed("STATUS", status_ ? status_() : nlohmann::ordered_json::object());
  count_clients();
  protocol::Status::Clients clients;
  clients.connected = stats_.connected;
  clients.max = options_.max_clients;
  clients.watching = stats_.watching;
  clients.accepted = stats_.accepted;
  clients.refused = stats_.refused;
  clients.dropped_stalled = stats_.dropped_stalled;
  clients.dropped_flooding = stats_.dropped_flooding;
  clients.bad_requests = stats_.bad_requests;
  clients.messages_sent = stats_.messages_sent;
  clients.messages_dropped = stats_.messages_dropped;
  clients.history_lost = stats_.history_lost;
  message["clients"] = protocol::to_json(clients);
  return message.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

}  // namespace omega::service

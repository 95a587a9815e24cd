#include "omegad/listen_socket.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <grp.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <utility>

#include "posix/unix_address.hpp"

namespace omega::service {
namespace {

constexpr int kBacklog = 128;

sockaddr_un address_of(const std::string& path) {
  const std::optional<sockaddr_un> address = unix_address(path);
  if (!address) {
    throw SocketError(
        fmt::format("socket path {} is {} characters long; a Unix socket path has at "
                    "most {}: choose a shorter server.socket or --socket",
                    path, path.size(), kMaxUnixSocketPath));
  }
  return *address;
}

/// What is at `path` before we bind: nothing, a dead socket, or a live server.
void clear_path(const std::string& path, bool& removed_stale) {
  struct stat st {};
  if (lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    throw SocketError(fmt::format("cannot check socket path {}: {}", path, std::strerror(errno)));
  }
  if (!S_ISSOCK(st.st_mode)) {
    throw SocketError(
        fmt::format("{} exists and is not a socket; omegad will not replace it: "
                    "remove it or choose another server.socket",
                    path));
  }
  UniqueFd probe(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!probe) throw SocketError(fmt::format("socket(): {}", std::strerror(errno)));
  const sockaddr_un address = address_of(path);
  const int rc = connect(probe.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address);
  const int err = errno;
  if (rc == 0) {
    ucred cred{};
    socklen_t len = sizeof cred;
    std::string who = "another process";
    if (getsockopt(probe.get(), SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0) {
      who = fmt::format("another process (pid {})", cred.pid);
    }
    throw SocketError(
        fmt::format("{} is live: {} is serving it, probably another omegad; stop it "
                    "first (systemctl stop omegad) or choose another server.socket "
                    "/ --socket",
                    path, who));
  }
  probe.reset();
  if (err != ECONNREFUSED) {
    throw SocketError(
        fmt::format("cannot probe existing socket {}: {}; remove it if no omegad is "
                    "running",
                    path, std::strerror(err)));
  }
  // Nobody listens: a socket left behind by a process that died.
  if (unlink(path.c_str()) != 0) {
    throw SocketError(fmt::format("cannot remove stale socket {}: {}", path, std::strerror(errno)));
  }
  removed_stale = true;
}

}  // namespace

ListenSocket ListenSocket::open(const std::string& path, mode_t mode, const std::string& group) {
  const int passed = sd_listen_fds(1);
  if (passed < 0) {
    throw SocketError(fmt::format("sd_listen_fds: {}", std::strerror(-passed)));
  }
  if (passed == 0) return create(path, mode, group);
  const int fd = SD_LISTEN_FDS_START;
  if (sd_is_socket_unix(fd, SOCK_STREAM, 1, nullptr, 0) <= 0) {
    throw SocketError(
        "systemd passed a descriptor that is not a listening Unix stream socket; check "
        "omegad.socket: ListenStream= must be a path");
  }
  const int flags = fcntl(fd, F_GETFL);
  fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  fcntl(fd, F_SETFD, FD_CLOEXEC);
  ListenSocket socket;
  socket.fd_.reset(fd);
  socket.activated_ = true;
  sockaddr_un address{};
  socklen_t len = sizeof address;
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&address), &len) == 0 && address.sun_path[0]) {
    socket.path_ = address.sun_path;
  }
  return socket;
}

ListenSocket ListenSocket::create(const std::string& path, mode_t mode, const std::string& group) {
  ListenSocket socket;
  const sockaddr_un address = address_of(path);
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw SocketError(
        fmt::format("cannot create socket {}: directory {} does not exist; create it "
                    "(the systemd unit's RuntimeDirectory=omegad does) or choose "
                    "another server.socket / --socket",
                    path, parent.string()));
  }
  clear_path(path, socket.removed_stale_);
  socket.fd_.reset(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!socket.fd_) throw SocketError(fmt::format("socket(): {}", std::strerror(errno)));
  // Bind with the final permissions already in place: no window in which the
  // socket exists with the umask's (maybe wider) mode.
  const mode_t old_umask = umask(static_cast<mode_t>(~mode & 0777));
  const int rc =
      bind(socket.fd_.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address);
  const int err = errno;
  umask(old_umask);
  if (rc != 0) {
    throw SocketError(
        fmt::format("cannot create socket {}: {}{}", path, std::strerror(err),
                    err == EACCES ? "; the directory is not writable by this user" : ""));
  }
  socket.path_ = path;
  if (chmod(path.c_str(), mode) != 0) {
    throw SocketError(fmt::format("chmod {:o} {}: {}", mode, path, std::strerror(errno)));
  }
  if (!group.empty()) {
    const struct group* entry = getgrnam(group.c_str());
    if (entry == nullptr) {
      throw SocketError(
          fmt::format("server.socket_group \"{}\" is not a group on this system; "
                      "create it (groupadd {}) or leave socket_group empty",
                      group, group));
    }
    if (chown(path.c_str(), static_cast<uid_t>(-1), entry->gr_gid) != 0) {
      throw SocketError(
          fmt::format("cannot give socket {} to group {}: {}; omegad must run as a "
                      "member of that group",
                      path, group, std::strerror(errno)));
    }
  }
  if (listen(socket.fd_.get(), kBacklog) != 0) {
    throw SocketError(fmt::format("listen on {}: {}", path, std::strerror(errno)));
  }
  return socket;
}

ListenSocket::ListenSocket(ListenSocket&& other) noexcept
    : fd_(std::move(other.fd_)),
      path_(std::move(other.path_)),
      activated_(other.activated_),
      removed_stale_(other.removed_stale_) {
  other.path_.clear();
}

ListenSocket::~ListenSocket() {
  fd_.reset();
  if (!activated_ && !path_.empty()) unlink(path_.c_str());
}

int ListenSocket::release_fd() noexcept {
  return fd_.release();
}

}  // namespace omega::service

// Calibration files written so that a crash leaves the old file or the new
// one, never a mix.
#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "omegactl/calibrate.hpp"
#include "posix/unique_fd.hpp"

namespace omega::ctl {

namespace {

[[noreturn]] void throw_io(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error(fmt::format(
      "cannot {} {}: {}; check that the directory exists and that you may write there (the "
      "packaged daemon's calibration lives in /var/lib/omegad: run as root or a member of "
      "the omegad group)",
      what, path, std::strerror(err)));
}

void fsync_directory(const std::string& dir) {
  const UniqueFd fd(open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!fd) throw_io("open the directory", dir, errno);
  if (fsync(fd.get()) != 0 && errno != EINVAL) throw_io("fsync the directory", dir, errno);
}

// Writes text to a fresh temporary file in dir, then renames it to target.
void write_and_rename(const std::string& dir, const std::string& target, std::string_view text,
                      mode_t mode) {
  std::string temp = dir + "/." + std::filesystem::path(target).filename().string() + ".XXXXXX";
  UniqueFd fd(mkstemp(temp.data()));
  if (!fd) throw_io("create a temporary file in", dir, errno);
  auto fail = [&](const char* what) {
    const int err = errno;
    fd.reset();
    unlink(temp.c_str());
    throw_io(what, temp, err);
  };
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(fd.get(), text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write");
    }
    done += static_cast<std::size_t>(n);
  }
  if (fchmod(fd.get(), mode) != 0) fail("set the mode of");
  if (fsync(fd.get()) != 0) fail("fsync");
  if (fd.close() != 0) {
    const int err = errno;
    unlink(temp.c_str());
    throw_io("close", temp, err);
  }
  if (rename(temp.c_str(), target.c_str()) != 0) {
    const int err = errno;
    unlink(temp.c_str());
    throw_io("rename the new file onto", target, err);
  }
}

}  // namespace

void write_file_atomically(const std::string& path, std::string_view text) {
  const std::filesystem::path p(path);
  const std::string dir = p.has_parent_path() ? p.parent_path().string() : std::string(".");
  mode_t mode = 0644;  // the daemon, often another user, must read it
  struct stat st {};
  if (stat(path.c_str(), &st) == 0) {
    mode = st.st_mode & 07777;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw_io("read the existing", path, errno);
    std::ostringstream old;
    old << in.rdbuf();
    // The backup first: until the rename below, path still holds the old
    // calibration, so a crash at any point leaves a usable file.
    write_and_rename(dir, path + ".bak", old.str(), mode);
  } else if (errno != ENOENT) {
    throw_io("inspect", path, errno);
  }
  write_and_rename(dir, path, text, mode);
  fsync_directory(dir);
}

}  // namespace omega::ctl

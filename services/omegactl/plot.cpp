#include "omegactl/plot.hpp"

#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

extern char** environ;

namespace omega::ctl {

std::vector<std::string> plot_script_candidates(const std::string& executable_dir) {
  std::vector<std::string> out;
  if (const char* env = std::getenv("OMEGA_PLOT_SCRIPT"); env != nullptr && *env != '\0') {
    out.emplace_back(env);
  }
  const std::filesystem::path dir(executable_dir);
  out.push_back((dir / "omega_plot.py").string());
  out.push_back((dir.parent_path() / "share" / "omegad" / "omega_plot.py").string());
  return out;
}

std::string plot_interpreter() {
  if (const char* env = std::getenv("OMEGA_PYTHON"); env != nullptr && *env != '\0') return env;
  if (access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

PlotCommand::PlotCommand(CLI::App& app)
    : Subcommand(app, "plot",
                 "Plot omega over time from an estimates CSV (omegactl replay -o) to SVG or PNG") {
  command().add_option("file", file_, "Estimates CSV: columns as docs/recording.md")->required();
  command().add_option("-o,--output", output_, "OUT.svg or OUT.png")->required();
  command().add_option("--title", title_, "Title (default: the file's name)");
}

int PlotCommand::run(const std::string& /*socket*/) {
  const std::string extension = std::filesystem::path(output_).extension().string();
  if (extension != ".svg" && extension != ".png") {
    std::fprintf(stderr, "omegactl plot: %s: the output must end in .svg or .png\n",
                 output_.c_str());
    return 2;
  }
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::vector<std::string> candidates =
      plot_script_candidates(ec ? std::string(".") : self.parent_path().string());
  std::string script;
  for (const std::string& candidate : candidates) {
    if (access(candidate.c_str(), R_OK) == 0) {
      script = candidate;
      break;
    }
  }
  if (script.empty()) {
    std::string tried;
    for (const std::string& c : candidates) tried += "\n  " + c;
    std::fprintf(stderr,
                 "omegactl plot: omega_plot.py not found; looked in:%s\nreinstall omegad or set "
                 "OMEGA_PLOT_SCRIPT to the script\n",
                 tried.c_str());
    return 1;
  }
  const std::string python = plot_interpreter();
  std::vector<std::string> argv = {python, script, file_, "-o", output_};
  if (!title_.empty()) {
    argv.push_back("--title");
    argv.push_back(title_);
  }
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = 0;
  if (const int err = posix_spawnp(&pid, python.c_str(), nullptr, nullptr, args.data(), environ);
      err != 0) {
    std::fprintf(stderr,
                 "omegactl plot: cannot run %s: %s; install python3-matplotlib (sudo apt install "
                 "python3-matplotlib) or set OMEGA_PYTHON\n",
                 python.c_str(), std::strerror(err));
    return 1;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 1;
  }
  if (!WIFEXITED(status)) {
    std::fprintf(stderr, "omegactl plot: %s %s stopped by signal %d\n", python.c_str(),
                 script.c_str(), WTERMSIG(status));
    return 1;
  }
  if (WEXITSTATUS(status) == 0) std::printf("written: %s\n", output_.c_str());
  return WEXITSTATUS(status);
}

}  // namespace omega::ctl

// An omegactl command with options of its own: it registers itself on the
// command line when constructed, and main() runs the one the user chose.
#pragma once

#include <string>

namespace CLI {
class App;
}

namespace omega::ctl {

class Subcommand {
 public:
  /// Adds `name` to `app`'s commands; the derived constructor adds options
  /// to command().
  Subcommand(CLI::App& app, const std::string& name, const std::string& description);
  virtual ~Subcommand() = default;
  Subcommand(const Subcommand&) = delete;
  Subcommand& operator=(const Subcommand&) = delete;

  /// The user chose this command (after parsing).
  [[nodiscard]] bool selected() const;
  /// Its exit status. `socket` is omegad's (--socket), for the commands
  /// that talk to the daemon; the offline ones ignore it.
  virtual int run(const std::string& socket) = 0;

 protected:
  [[nodiscard]] CLI::App& command() const { return *command_; }

 private:
  CLI::App* command_;
};

}  // namespace omega::ctl

#include "subcommand.hpp"

#include <CLI/CLI.hpp>

namespace omega::ctl {

Subcommand::Subcommand(CLI::App& app, const std::string& name, const std::string& description)
    : command_(app.add_subcommand(name, description)) {}

bool Subcommand::selected() const {
  return command_->parsed();
}

}  // namespace omega::ctl

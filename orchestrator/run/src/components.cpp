#include "cdlab/run/components.hpp"

#include <unistd.h>
#include <algorithm>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "cdlab/config/controllers.hpp"
#include "cdlab/controllers/builtin.hpp"
#include "cdlab/core/text_format.hpp"
#include "cdlab/process/child_process.hpp"

namespace cdlab::orchestrator {
using core::seconds;

namespace fs = std::filesystem;

namespace {

bool executable_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

/// A sibling executable of cdlab (plant, identifier, the built-in controller node).
std::string sibling(const std::string& bin_dir, const std::string& exe, const std::string& id) {
  const fs::path p = fs::path(bin_dir) / exe;
  if (!executable_file(p))
    throw std::runtime_error("component " + id + ": " + exe + " not found (or not executable) at " +
                             p.string() + " (build it, or pass --bin-dir)");
  return p.string();
}

bool built_in(const config::ControllerSpec& spec) {
  return controllers::builtin_controllers().has(spec.kind) && !spec.external();
}

}  // namespace

std::vector<std::string> dds_arguments(const dds::DdsOptions& d) {
  std::vector<std::string> a{"--domain", std::to_string(d.domain), "--partition", d.partition};
  // A child gives its orchestrator twice the grace the orchestrator gives it (the defaults:
  // 200 and 400 ms), so a stall the orchestrator forgives does not stop the child.
  a.insert(a.end(),
           {"--liveliness-grace",
            std::to_string(std::max(2 * d.liveliness_grace_ms, dds::kOrchestratorLapseGraceMs))});
  // Each component takes its own role's files from the same directory.
  if (!d.network.security.empty())
    a.insert(a.end(), {"--security", fs::absolute(d.network.security).string()});
  if (!d.network.config.empty()) {
    a.insert(a.end(), {"--dds-config", d.network.config});
    return a;
  }
  a.insert(a.end(), {"--dds-interface", d.network.interface});
  for (const auto& peer : d.network.peers) a.insert(a.end(), {"--dds-peer", peer});
  if (d.network.multicast) a.emplace_back("--dds-multicast");
  return a;
}

std::vector<std::string> run_components(const config::Scenario& s) {
  std::vector<std::string> ids{"plant", "identifier"};
  for (const auto& [name, spec] : s.controllers) ids.push_back(name);
  return ids;
}

std::string resolve_executable(const std::string& command, const std::string& key) {
  if (command.find('/') != std::string::npos) {
    const fs::path p = fs::absolute(command);
    std::error_code ec;
    if (!fs::exists(p, ec)) throw config::ScenarioError(key, p.string() + " does not exist");
    if (!executable_file(p))
      throw config::ScenarioError(key, p.string() + " is not an executable file");
    return p.string();
  }
  const char* path = std::getenv("PATH");
  std::string dirs = path != nullptr ? path : "";
  for (std::size_t start = 0; start <= dirs.size();) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = dirs.substr(start, end - start);
    const fs::path p = fs::path(dir.empty() ? "." : dir) / command;
    if (executable_file(p)) return p.string();
    start = end + 1;
  }
  throw config::ScenarioError(key, "\"" + command + "\" is not an executable on PATH");
}

std::vector<LaunchSpec> launch_plan(const config::Scenario& s, const std::string& bin_dir,
                                    const dds::DdsOptions& dds) {
  const std::vector<std::string> net = dds_arguments(dds);
  // Every component this orchestrator starts ends when it dies, even by kill -9.
  const std::vector<std::string> parent{"--parent-pid", std::to_string(::getpid())};
  std::vector<LaunchSpec> plan;
  auto add = [&](const std::string& id, std::vector<std::string> argv) {
    argv.insert(argv.end(), parent.begin(), parent.end());
    argv.insert(argv.end(), net.begin(), net.end());
    plan.push_back({id, std::move(argv)});
  };
  add("plant", {sibling(bin_dir, "cdlab-plant", "plant")});
  add("identifier", {sibling(bin_dir, "cdlab-identifier", "identifier")});
  for (const auto& [name, spec] : s.controllers) {
    const std::vector<std::string> identity{"--id", name, "--strength",
                                            std::to_string(spec.strength)};
    std::vector<std::string> argv;
    if (built_in(spec)) {
      argv = {sibling(bin_dir, "cdlab-controller", name), "--controller", spec.kind};
    } else if (spec.external()) {
      argv = {resolve_executable(spec.command, "controllers." + name + ".command")};
      argv.insert(argv.end(), spec.args.begin(), spec.args.end());
    } else {
      throw config::ScenarioError("controllers." + name + ".kind",
                                  "no built-in controller kind \"" + spec.kind +
                                      "\"; an external one needs command = \"...\"");
    }
    argv.insert(argv.end(), identity.begin(), identity.end());
    add(name, std::move(argv));
  }
  return plan;
}

void check_controllers(const config::Scenario& s, core::Timeout timeout) {
  config::validate_controllers(controllers::builtin_controllers(), s);
  for (const auto& [name, spec] : s.controllers) {
    if (!spec.external()) continue;
    const std::string key = "controllers." + name;
    std::error_code ec;
    if (!fs::is_regular_file(s.origin, ec))
      throw config::ScenarioError(
          key, "cannot be checked: the scenario is not a file (" + s.origin + ")");
    std::vector<std::string> argv{resolve_executable(spec.command, key + ".command")};
    argv.insert(argv.end(), spec.args.begin(), spec.args.end());
    argv.insert(argv.end(), {"--check-scenario", s.origin, "--id", name});
    // Its messages go to this terminal (stdout/stderr inherited).
    ChildProcess check(key, argv);
    const auto rc = check.wait(timeout);
    if (!rc) {
      check.stop();
      throw std::runtime_error(key + ": " + argv.front() + " --check-scenario did not end within " +
                               seconds(timeout));
    }
    if (*rc != 0)
      throw config::ScenarioError(key, argv.front() + " --check-scenario refused it (exit code " +
                                           std::to_string(*rc) + ")");
  }
}

}  // namespace cdlab::orchestrator

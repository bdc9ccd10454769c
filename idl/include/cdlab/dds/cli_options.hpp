#pragma once
// The DDS options every cdlab executable shares, for CLI11: domain, partition, network.

#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "cdlab/dds/participant.hpp"
#include "cdlab/dds/qos.hpp"
#include "cdlab/dds/signals.hpp"

namespace cdlab::dds {

struct DdsOptions {
  int domain = 0;
  std::string partition = "cdlab";
  NetworkSettings network;
  /// How long a lapsed Status lease must stay lapsed before its writer counts as gone
  /// (liveliness_watch.hpp): the orchestrator's grace for its components, a component's for
  /// its orchestrator.
  int liveliness_grace_ms = kOrchestratorLapseGraceMs;
};

/// Adds the DDS options to `app`. `role` is the DDS Security role this executable takes
/// (kSecurityRoles: its identity and permissions when --security is given).
inline void add_dds_options(CLI::App& app, DdsOptions& o, std::string_view role = {}) {
  o.network.role = std::string(role);
  app.add_option("--domain", o.domain, "DDS domain id (isolates runs)")
      ->check(CLI::Range(0, 230))
      ->capture_default_str();
  app.add_option("--partition", o.partition, "DDS partition of the run group")
      ->capture_default_str();
  app.add_option("--dds-interface", o.network.interface,
                 "network interface name or address for DDS (\"lo\": this host only)")
      ->capture_default_str();
  app.add_option("--dds-peer", o.network.peers,
                 "unicast discovery peer address (repeat for several hosts)");
  app.add_flag("--dds-multicast", o.network.multicast,
               "use multicast discovery (only where the network allows it)");
  app.add_option("--dds-config", o.network.config,
                 "complete Cyclone DDS XML configuration (file:// URI or XML), replaces the "
                 "interface/peer options");
  app.add_option("--security", o.network.security,
                 "DDS Security: directory made by `cdlab security init` (authenticated, "
                 "encrypted, per-role permissions; docs/SECURITY.md)")
      ->type_name("DIR");
  o.liveliness_grace_ms = role == "orchestrator" ? kPeerLapseGraceMs : kOrchestratorLapseGraceMs;
  app.add_option("--liveliness-grace", o.liveliness_grace_ms,
                 "ms a lapsed liveliness lease (250 ms) must stay lapsed before its process "
                 "counts as gone; raise it on a machine so loaded that live processes stall")
      ->check(CLI::Range(0, 60000))
      ->type_name("MS")
      ->capture_default_str();
}

/// Check of an unsigned integer option (a seed, a sample index). CLI11 2.1 reads "-1" as
/// 2^64 - 1 and saturates an overflow; this runs on the text before the conversion, so both are
/// refused with the flag and the value.
inline const CLI::Validator UnsignedInteger(
    [](std::string& text) -> std::string {
      std::uint64_t v = 0;
      const char* end = text.data() + text.size();
      const auto r = std::from_chars(text.data(), end, v);
      if (text.empty() || r.ec != std::errc() || r.ptr != end)
        return "must be an integer in 0..18446744073709551615, got " + text;
      return {};
    },
    "UINT64", "unsigned integer");

/// --parent-pid P: this process gets SIGTERM when its parent dies (Linux parent-death
/// signal), so the components of a `cdlab run` never outlive an orchestrator killed with
/// kill -9; with the handlers of StopSignals installed that SIGTERM ends the process at once
/// (StopSignals::exit_when_orphaned). If the parent is already gone (not P any more), the
/// signal is raised at once.
inline void exit_with_parent(pid_t parent) {
  if (parent <= 0) return;
  StopSignals::exit_when_orphaned(parent);
  (void)::prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (::getppid() != parent) (void)::raise(SIGTERM);
}

/// Parses the command line of `program` (adding --parent-pid, see exit_with_parent), then
/// validates the network settings of `dds` when given. Returns the exit code when that ends
/// the program: 0 after --help, 2 on a bad option (CLI11's message) or a bad network setting
/// ("<program>: <why>" on stderr); std::nullopt when the program goes on. Checks of option
/// combinations belong in app.callback(): a CLI::ValidationError thrown there is a bad option
/// too. Call it before the process installs its signal handlers (dds::Component::run does),
/// so an orphan's SIGTERM ends it at once.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv,
                                             const std::string& program,
                                             const DdsOptions* dds = nullptr) {
  int parent = 0;
  app.add_option("--parent-pid", parent,
                 "exit when this process (the orchestrator that started it) dies")
      ->check(CLI::PositiveNumber);
  try {
    app.parse(argc, argv);
    if (dds != nullptr) dds->network.validate();
    exit_with_parent(static_cast<pid_t>(parent));
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
    return 2;
  }
  return std::nullopt;
}

}  // namespace cdlab::dds

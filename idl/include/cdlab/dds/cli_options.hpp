#pragma once
// The DDS options every cdlab executable shares, for CLI11: domain, partition, network.

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <string>

#include "cdlab/dds/participant.hpp"

namespace cdlab::dds {

struct DdsOptions {
  int domain = 0;
  std::string partition = "cdlab";
  NetworkSettings network;
};

inline void add_dds_options(CLI::App& app, DdsOptions& o) {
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
}

}  // namespace cdlab::dds

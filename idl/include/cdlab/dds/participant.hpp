#pragma once
// A DDS domain participant with the Cyclone configuration cdlab needs, plus the publisher and
// subscriber of the run's partition.
//
// Network placement is explicit (docs/DESIGN.md §2): by default everything stays on the loopback
// interface with unicast discovery to 127.0.0.1, so a local run never sends a packet to the
// machine's network. Spreading components over hosts means naming the interface and the
// peers (NetworkSettings), or handing over a complete Cyclone XML configuration.

#include <dds/dds.h>

#include <string>
#include <vector>

#include "cdlab/dds/entity.hpp"

namespace cdlab::dds {

struct NetworkSettings {
  /// Network interface name or address Cyclone binds to ("lo" keeps a run on this host).
  std::string interface = "lo";
  /// Unicast discovery peers (addresses or host names); empty: 127.0.0.1 on "lo".
  std::vector<std::string> peers;
  /// Use multicast for discovery and data (only where the network allows it).
  bool multicast = false;
  /// A complete Cyclone XML configuration (file path or XML text) that replaces all of the
  /// above when non-empty.
  std::string config;
  /// Highest automatic participant index probed by unicast discovery (processes per host).
  int max_participants = 40;

  void validate() const;
  /// The Cyclone XML these settings stand for.
  std::string cyclone_xml() const;
};

class Participant {
 public:
  /// Creates (or joins, within this process) domain `domain_id` with the given network
  /// settings, and a publisher/subscriber in `partition`.
  Participant(int domain_id, const std::string& partition, const NetworkSettings& network = {});
  dds_entity_t get() const { return participant_.get(); }
  dds_entity_t publisher() const { return publisher_.get(); }
  dds_entity_t subscriber() const { return subscriber_.get(); }
  int domain_id() const { return domain_id_; }
  const std::string& partition() const { return partition_; }

 private:
  int domain_id_;
  std::string partition_;
  Entity domain_;  // set when this participant created the domain
  Entity participant_;
  Entity publisher_;
  Entity subscriber_;
};

}  // namespace cdlab::dds

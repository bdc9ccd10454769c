#pragma once
// A DDS domain participant with the Cyclone configuration cdlab needs, plus the publisher and
// subscriber of the run's partition.
//
// Network placement is explicit (docs/DESIGN.md §2): by default everything stays on the loopback
// interface with unicast discovery to 127.0.0.1, so a local run never sends a packet to the
// machine's network. Spreading components over hosts means naming the interface and the
// peers (NetworkSettings), or handing over a complete Cyclone XML configuration.

#include <dds/dds.h>

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cdlab/dds/entity.hpp"

namespace cdlab::dds {

/// The roles of DDS Security (docs/SECURITY.md): each has its own identity certificate and
/// permissions; `cdlab security init` makes one of each.
inline constexpr std::array<std::string_view, 5> kSecurityRoles{"plant", "identifier", "controller",
                                                                "orchestrator", "observer"};

/// The files of one role in a directory made by `cdlab security init` (docs/SECURITY.md).
struct SecurityFiles {
  std::string identity_ca;     ///< DIR/identity_ca.pem
  std::string permissions_ca;  ///< DIR/permissions_ca.pem
  std::string governance;      ///< DIR/governance.p7s (signed by the permissions CA)
  std::string certificate;     ///< DIR/ROLE/cert.pem (signed by the identity CA)
  std::string private_key;     ///< DIR/ROLE/key.pem
  std::string permissions;     ///< DIR/ROLE/permissions.p7s (signed by the permissions CA)
  /// The six files as (name, path) in that order.
  std::array<std::pair<std::string_view, std::string>, 6> all() const;
};
/// The file layout of `role` under `dir` (no file is opened).
SecurityFiles security_files(const std::string& dir, std::string_view role);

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
  /// DDS Security: a directory made by `cdlab security init`; empty: no security (plain RTPS).
  std::string security;
  /// The role whose identity and permissions this process uses (one of kSecurityRoles); each
  /// executable sets its own. Needed when `security` is set.
  std::string role;

  /// Throws std::invalid_argument naming the setting (network.interface, network.peers,
  /// --security, ...) and the offending value: every value that goes into the Cyclone XML is
  /// checked against what an interface name, address or host name may contain; with
  /// `security`, the role must be known and each of its files a readable regular file.
  void validate() const;
  /// The Cyclone XML these settings stand for (values XML-escaped as well as validated). With
  /// `security`, a <Security> section with the plugins from the libddsc package and the
  /// role's files; with `config` as well, that section follows the user's configuration as a
  /// second fragment (Cyclone merges them).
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

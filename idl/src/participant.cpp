#include "cdlab/dds/participant.hpp"

#include <stdexcept>

#include "cdlab/dds/qos.hpp"

namespace cdlab::dds {

void NetworkSettings::validate() const {
  if (config.empty() && interface.empty())
    throw std::invalid_argument("network.interface: empty (use \"lo\" for a local run)");
  if (max_participants < 1 || max_participants > 120)
    throw std::invalid_argument("network.max_participants: " + std::to_string(max_participants) +
                                " is outside 1..120");
  for (const auto& p : peers)
    if (p.empty()) throw std::invalid_argument("network.peers: empty peer address");
}

std::string NetworkSettings::cyclone_xml() const {
  if (!config.empty()) return config;
  std::string xml = "<CycloneDDS><Domain Id=\"any\"><General><Interfaces>";
  xml += "<NetworkInterface " +
         std::string(interface.find_first_of("0123456789:") == 0 ? "address" : "name") + "=\"" +
         interface + "\"/>";
  xml += "</Interfaces>";
  xml += std::string("<AllowMulticast>") + (multicast ? "spdp" : "false") + "</AllowMulticast>";
  xml += "</General><Discovery><ParticipantIndex>auto</ParticipantIndex>";
  xml +=
      "<MaxAutoParticipantIndex>" + std::to_string(max_participants) + "</MaxAutoParticipantIndex>";
  std::vector<std::string> all_peers = peers;
  if (all_peers.empty() && !multicast) all_peers.push_back("127.0.0.1");
  if (!all_peers.empty()) {
    xml += "<Peers>";
    for (const auto& p : all_peers) xml += "<Peer address=\"" + p + "\"/>";
    xml += "</Peers>";
  }
  xml += "</Discovery>";
  // A deleted writer waits at most this long for readers to acknowledge its last samples
  // (Cyclone's default is 1 s): a component told to exit (SHUTDOWN, SIGTERM, its parent gone)
  // is gone within half a second even when its peers have vanished.
  xml += "<Internal><WriterLingerDuration>200 ms</WriterLingerDuration></Internal>";
  xml += "</Domain></CycloneDDS>";
  return xml;
}

Participant::Participant(int domain_id, const std::string& partition,
                         const NetworkSettings& network)
    : domain_id_(domain_id), partition_(partition) {
  if (domain_id < 0 || domain_id > 230)
    throw std::invalid_argument("domain id " + std::to_string(domain_id) + " is outside 0..230");
  network.validate();
  const std::string xml = network.cyclone_xml();
  const dds_entity_t domain =
      dds_create_domain(static_cast<dds_domainid_t>(domain_id), xml.c_str());
  // A second participant in the same process joins the existing domain (whose configuration
  // was fixed by the first).
  if (domain >= 0)
    domain_ = Entity(domain, "dds_create_domain");
  else if (domain != DDS_RETCODE_PRECONDITION_NOT_MET)
    check(domain, "dds_create_domain");
  participant_ =
      Entity(dds_create_participant(static_cast<dds_domainid_t>(domain_id), nullptr, nullptr),
             "dds_create_participant");
  const Qos part = partition_qos(partition);
  publisher_ =
      Entity(dds_create_publisher(participant_.get(), part.get(), nullptr), "dds_create_publisher");
  subscriber_ = Entity(dds_create_subscriber(participant_.get(), part.get(), nullptr),
                       "dds_create_subscriber");
}

}  // namespace cdlab::dds

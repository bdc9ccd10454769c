// A DDS program of another vendor, built with eProsima Fast DDS from cdlab's own IDL
// (fastddsgen at build time): what a user who brings a Fast DDS node to a cdlab run writes.
// It links no cdlab code and no Cyclone DDS.
//
//   cdlab-fastdds-peer read    --domain D --partition P --out FILE [--idle-exit S]
//       reads every Profile and AppliedInput of the partition and writes one line per sample
//       to FILE, doubles as the hex of their bits (so the test compares bit for bit):
//         profile <k> <t> <n> <y...> <n> <y_clean...>
//         applied <k> <t> <controller_id hex> <flags> <n> <u...> <m> <command...>
//       Ends on SIGTERM/SIGINT, or after S seconds without a sample once one came.
//   cdlab-fastdds-peer control --domain D --partition P --out FILE --samples N
//       a controller: answers every Profile k < N (not a repeat) with ActuatorCommand
//       {run_id, k, "fastdds", u_j = 0.01 sin(k + j)} over EXCLUSIVE ownership (strength 30,
//       automatic liveliness of 200 ms, as cdlab's command writers), and writes
//         sent <k> <n> <u...>
//       per command. Ends after answering sample N - 1, on a signal, or after --idle-exit.
//
// Network: only UDPv4 on 127.0.0.1 (no shared memory, no multicast), discovery by unicast to
// the local ports of participant ids 0..40 (cdlab pins its participants to loopback the same
// way; Cyclone and Fast DDS use the same RTPS port mapping).

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "cdlab.h"
#include "cdlabPubSubTypes.h"
#include "line_format.hpp"

namespace {

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

struct Args {
  std::string mode;
  int domain = -1;
  std::string partition;
  std::string out;
  long samples = 100;
  double idle_exit = 0.0;
  std::string security;  // a `cdlab security init` folder: DDS Security as role `role`
  std::string role = "observer";
};

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(
      stderr,
      "cdlab-fastdds-peer: %s\n"
      "usage: cdlab-fastdds-peer read|control --domain D --partition P --out FILE "
      "[--samples N] [--idle-exit SECONDS] [--security DIR [--role observer|controller]]\n",
      why.c_str());
  std::exit(2);
}

Args parse(int argc, char** argv) {
  if (argc < 2) usage("no mode");
  Args a;
  a.mode = argv[1];
  if (a.mode != "read" && a.mode != "control") usage("unknown mode '" + a.mode + "'");
  for (int i = 2; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) usage(flag + " needs a value");
    const std::string value = argv[++i];
    char* end = nullptr;
    if (flag == "--domain") {
      a.domain = static_cast<int>(std::strtol(value.c_str(), &end, 10));
      if (*end != '\0' || a.domain < 0 || a.domain > 230) usage("--domain: " + value);
    } else if (flag == "--partition") {
      a.partition = value;
    } else if (flag == "--out") {
      a.out = value;
    } else if (flag == "--samples") {
      a.samples = std::strtol(value.c_str(), &end, 10);
      if (*end != '\0' || a.samples < 1 || a.samples > 1000000) usage("--samples: " + value);
    } else if (flag == "--security") {
      a.security = value;
    } else if (flag == "--role") {
      a.role = value;
      if (a.role != "observer" && a.role != "controller") usage("--role: " + value);
    } else if (flag == "--idle-exit") {
      a.idle_exit = std::strtod(value.c_str(), &end);
      if (*end != '\0' || !(a.idle_exit >= 0) || a.idle_exit > 3600) usage("--idle-exit: " + value);
    } else {
      usage("unknown flag " + flag);
    }
  }
  if (a.domain < 0) usage("--domain is required");
  if (a.out.empty()) usage("--out is required");
  return a;
}

void put(std::FILE* f, const std::vector<double>& v) {
  std::fprintf(f, " %zu", v.size());
  for (double x : v) std::fprintf(f, " %s", interop::hex_bits(x).c_str());
}

/// DDS Security with the files of `cdlab security init DIR` for `role`: the builtin plugins
/// (PKI-DH, Access-Permissions, AES-GCM-GMAC) that cdlab's Cyclone participants load.
bool add_security(DomainParticipantQos& pq, const std::string& dir, const std::string& role) {
  const std::string files[] = {
      dir + "/identity_ca.pem",      dir + "/permissions_ca.pem",
      dir + "/governance.p7s",       dir + "/" + role + "/cert.pem",
      dir + "/" + role + "/key.pem", dir + "/" + role + "/permissions.p7s"};
  for (const auto& f : files)
    if (std::FILE* probe = std::fopen(f.c_str(), "r")) {
      std::fclose(probe);
    } else {
      std::fprintf(stderr, "cdlab-fastdds-peer: --security: cannot read %s\n", f.c_str());
      return false;
    }
  auto& props = pq.properties().properties();
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + files[0]);
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + files[3]);
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + files[4]);
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca",
                     "file://" + files[1]);
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", "file://" + files[2]);
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + files[5]);
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  return true;
}

DomainParticipant* loopback_participant(int domain, const Args& a) {
  DomainParticipantQos pq = PARTICIPANT_QOS_DEFAULT;
  pq.name("cdlab-fastdds-peer");
  if (!a.security.empty() && !add_security(pq, a.security, a.role)) return nullptr;
  pq.transport().use_builtin_transports = false;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  // cdlab's participants take indices 0..40 (MaxAutoParticipantIndex): reach all of them.
  udp->maxInitialPeersRange = 41;
  pq.transport().user_transports.push_back(udp);
  Locator_t loopback;
  IPLocator::setIPv4(loopback, 127, 0, 0, 1);
  auto& builtin = pq.wire_protocol().builtin;
  builtin.initialPeersList.push_back(loopback);
  // Unicast metatraffic on loopback only: no multicast group is joined or sent to.
  builtin.metatrafficUnicastLocatorList.push_back(loopback);
  builtin.metatrafficMulticastLocatorList.clear();
  pq.wire_protocol().default_unicast_locator_list.push_back(loopback);
  return DomainParticipantFactory::get_instance()->create_participant(domain, pq);
}

template <class PubSubType>
Topic* make_topic(DomainParticipant* p, const char* name) {
  TypeSupport type(new PubSubType());
  if (type.register_type(p) != ReturnCode_t::RETCODE_OK) return nullptr;
  return p->create_topic(name, type.get_type_name(), TOPIC_QOS_DEFAULT);
}

DataReaderQos data_reader_qos() {
  DataReaderQos q = DATAREADER_QOS_DEFAULT;
  q.reliability().kind = RELIABLE_RELIABILITY_QOS;
  q.durability().kind = VOLATILE_DURABILITY_QOS;
  q.history().kind = KEEP_ALL_HISTORY_QOS;
  return q;
}

int run_reader(const Args& a, DomainParticipant* p, std::FILE* out) {
  SubscriberQos sq = SUBSCRIBER_QOS_DEFAULT;
  sq.partition().push_back(a.partition.c_str());
  Subscriber* sub = p->create_subscriber(sq);
  Topic* profile_topic = make_topic<cdlab::msg::ProfilePubSubType>(p, "cdlab_Profile");
  Topic* applied_topic = make_topic<cdlab::msg::AppliedInputPubSubType>(p, "cdlab_AppliedInput");
  if (sub == nullptr || profile_topic == nullptr || applied_topic == nullptr) {
    std::fprintf(stderr, "cdlab-fastdds-peer: cannot create the subscriber or topics\n");
    return 1;
  }
  DataReader* profiles = sub->create_datareader(profile_topic, data_reader_qos());
  DataReader* applied = sub->create_datareader(applied_topic, data_reader_qos());
  if (profiles == nullptr || applied == nullptr) {
    std::fprintf(stderr, "cdlab-fastdds-peer: cannot create the readers\n");
    return 1;
  }
  std::fprintf(stderr, "cdlab-fastdds-peer: reading domain %d, partition '%s'\n", a.domain,
               a.partition.c_str());
  cdlab::msg::Profile pr;
  cdlab::msg::AppliedInput ap;
  SampleInfo info;
  long long got = 0;
  auto last = std::chrono::steady_clock::now();
  while (!g_stop) {
    bool any = false;
    while (profiles->take_next_sample(&pr, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      any = true;
      std::fprintf(out, "profile %llu %s", static_cast<unsigned long long>(pr.k()),
                   interop::hex_bits(pr.t()).c_str());
      put(out, pr.y());
      put(out, pr.y_clean());
      std::fputc('\n', out);
    }
    while (applied->take_next_sample(&ap, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      any = true;
      std::fprintf(out, "applied %llu %s %s %u", static_cast<unsigned long long>(ap.k()),
                   interop::hex_bits(ap.t()).c_str(), interop::hex_text(ap.controller_id()).c_str(),
                   ap.flags());
      put(out, ap.u());
      put(out, ap.command());
      std::fputc('\n', out);
    }
    const auto now = std::chrono::steady_clock::now();
    if (any) {
      ++got;
      last = now;
    } else if (a.idle_exit > 0 && got > 0 &&
               std::chrono::duration<double>(now - last).count() > a.idle_exit) {
      break;
    }
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return 0;
}

int run_controller(const Args& a, DomainParticipant* p, std::FILE* out) {
  SubscriberQos sq = SUBSCRIBER_QOS_DEFAULT;
  sq.partition().push_back(a.partition.c_str());
  PublisherQos pubq = PUBLISHER_QOS_DEFAULT;
  pubq.partition().push_back(a.partition.c_str());
  Subscriber* sub = p->create_subscriber(sq);
  Publisher* pub = p->create_publisher(pubq);
  Topic* profile_topic = make_topic<cdlab::msg::ProfilePubSubType>(p, "cdlab_Profile");
  Topic* command_topic =
      make_topic<cdlab::msg::ActuatorCommandPubSubType>(p, "cdlab_ActuatorCommand");
  if (sub == nullptr || pub == nullptr || profile_topic == nullptr || command_topic == nullptr) {
    std::fprintf(stderr, "cdlab-fastdds-peer: cannot create the endpoints' factories\n");
    return 1;
  }
  DataReader* profiles = sub->create_datareader(profile_topic, data_reader_qos());
  DataWriterQos wq = DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = RELIABLE_RELIABILITY_QOS;
  wq.durability().kind = VOLATILE_DURABILITY_QOS;
  wq.history().kind = KEEP_LAST_HISTORY_QOS;
  wq.history().depth = 4;
  wq.ownership().kind = EXCLUSIVE_OWNERSHIP_QOS;
  wq.ownership_strength().value = 30;
  wq.liveliness().kind = AUTOMATIC_LIVELINESS_QOS;
  wq.liveliness().lease_duration = eprosima::fastrtps::Duration_t(0, 200000000);
  wq.liveliness().announcement_period = eprosima::fastrtps::Duration_t(0, 50000000);
  DataWriter* commands = pub->create_datawriter(command_topic, wq);
  if (profiles == nullptr || commands == nullptr) {
    std::fprintf(stderr, "cdlab-fastdds-peer: cannot create the reader or the writer\n");
    return 1;
  }
  std::fprintf(stderr, "cdlab-fastdds-peer: controlling domain %d, partition '%s', %ld samples\n",
               a.domain, a.partition.c_str(), a.samples);
  // The test starts the plant's clock once this says both directions matched.
  for (int i = 0; i < 4000 && !g_stop; ++i) {
    PublicationMatchedStatus pm;
    SubscriptionMatchedStatus sm;
    commands->get_publication_matched_status(pm);
    profiles->get_subscription_matched_status(sm);
    if (pm.current_count > 0 && sm.current_count > 0) {
      std::fprintf(stderr, "cdlab-fastdds-peer: matched the plant\n");
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  cdlab::msg::Profile pr;
  cdlab::msg::ActuatorCommand cmd;
  cmd.controller_id("fastdds");
  SampleInfo info;
  auto last = std::chrono::steady_clock::now();
  bool any_seen = false;
  while (!g_stop) {
    bool any = false;
    while (profiles->take_next_sample(&pr, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || pr.repeat()) continue;
      any = true;
      const long long k = static_cast<long long>(pr.k());
      if (k >= a.samples) continue;
      std::vector<double> u(pr.u_applied().size());
      for (std::size_t j = 0; j < u.size(); ++j)
        u[j] = 0.01 * std::sin(static_cast<double>(k) + static_cast<double>(j));
      cmd.run_id(pr.run_id());
      cmd.k(pr.k());
      cmd.u(u);
      if (commands->write(&cmd) != true) {
        std::fprintf(stderr, "cdlab-fastdds-peer: write of command %lld failed\n", k);
        return 1;
      }
      std::fprintf(out, "sent %lld", k);
      put(out, u);
      std::fputc('\n', out);
      std::fflush(out);
      if (k == a.samples - 1) return 0;
    }
    const auto now = std::chrono::steady_clock::now();
    if (any) {
      any_seen = true;
      last = now;
    } else {
      if (a.idle_exit > 0 && any_seen &&
          std::chrono::duration<double>(now - last).count() > a.idle_exit)
        break;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  if (std::getenv("CDLAB_FASTDDS_VERBOSE") != nullptr)
    eprosima::fastdds::dds::Log::SetVerbosity(eprosima::fastdds::dds::Log::Kind::Info);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::FILE* out = std::fopen(a.out.c_str(), "w");
  if (out == nullptr) {
    std::fprintf(stderr, "cdlab-fastdds-peer: cannot write %s: %s\n", a.out.c_str(),
                 std::strerror(errno));
    return 1;
  }
  DomainParticipant* p = loopback_participant(a.domain, a);
  if (p == nullptr) {
    std::fprintf(stderr, "cdlab-fastdds-peer: cannot create a participant on domain %d\n",
                 a.domain);
    return 1;
  }
  const int rc = a.mode == "read" ? run_reader(a, p, out) : run_controller(a, p, out);
  std::fclose(out);
  p->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(p);
  return rc;
}

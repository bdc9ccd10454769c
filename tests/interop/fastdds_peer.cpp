// A DDS program of another vendor, built with eProsima Fast DDS from cdlab's own IDL
// (fastddsgen at build time): what a user who brings a Fast DDS node to a cdlab run writes.
// It links no cdlab code and no Cyclone DDS (toml++ reads the scenario for --check-scenario).
//
//   cdlab-fastdds-peer read    --domain D --partition P --out FILE [--idle-exit S]
//       reads every Profile and AppliedInput of the partition and writes one line per sample
//       to FILE, doubles as the hex of their bits (so the test compares bit for bit):
//         profile <k> <t> <n> <y...> <n> <y_clean...>
//         applied <k> <t> <controller_id hex> <flags> <n> <u...> <m> <command...>
//       Ends on SIGTERM/SIGINT, or after S seconds without a sample once one came.
//   cdlab-fastdds-peer control [--gain G] [--id ID] [--strength S] [--out FILE] [--samples N]
//                              [--active] [--idle-exit S] --domain D --partition P
//       a foreign controller meeting docs/INTEROP.md "The contract of a foreign component":
//       Control answered on Status, a Status heartbeat with the controller's state words, a
//       ControllerDesign for every ProcessModel of its run, and commands while it owns the
//       samples (ACTIVATE at K .. DEACTIVATE at K'), over EXCLUSIVE ownership (strength S,
//       1-29; automatic liveliness of 200 ms). Its law is an integral action per actuator,
//       u_k = u_applied_k - G y_k (G = 0.01 by default): closed loop, bumpless from the input
//       the plant holds. A repeated Profile it answered is answered again with the same
//       command. With --active it owns every sample from the start (a plant driven by hand).
//       With --out it writes, per command it sends,
//         sent <k> <n> <u...>
//       Ends on SHUTDOWN, a signal, after answering sample N - 1 (--samples), when the
//       process --parent-pid names is gone, or after --idle-exit seconds without a Profile.
//   cdlab-fastdds-peer control ... --check-scenario FILE --id ID
//       what `cdlab check` and `cdlab run` call for an external controller: exit 0 when
//       [controllers.ID] of FILE has no key of its own (its settings are this program's flags,
//       `args` in the table) and no arm of FILE with model = "true" uses ID (this controller
//       cannot design on the plant's true model); otherwise a message and exit 1.
//
// cdlab run passes the flags of every component (--id, --strength, --parent-pid,
// --liveliness-grace, --dds-interface, --dds-peer, ...). Network: only UDPv4 on 127.0.0.1 (no
// shared memory, no multicast), discovery by unicast to the local ports of participant ids
// 0..40 (cdlab pins its participants to loopback the same way; Cyclone and Fast DDS use the
// same RTPS port mapping); an interface or peer off this host is refused.

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <toml++/toml.h>
#include <unistd.h>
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
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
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
  long samples = 0;  // control: 0 = no end
  double idle_exit = 0.0;
  std::string security;  // a `cdlab security init` folder: DDS Security as role `role`
  std::string role = "observer";
  // control
  std::string id = "fastdds";
  int strength = 10;
  double gain = 0.01;
  bool active = false;
  long parent_pid = 0;
  std::string check_scenario;
};

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "cdlab-fastdds-peer: %s\n"
               "usage: cdlab-fastdds-peer read|control --domain D --partition P [--out FILE] "
               "[--samples N] [--idle-exit SECONDS] [--security DIR [--role observer|controller]]"
               " [--id ID] [--strength 1-29] [--gain G] [--active] [--parent-pid P] "
               "[--check-scenario FILE]\n",
               why.c_str());
  std::exit(2);
}

bool loopback(const std::string& where) {
  return where == "lo" || where == "127.0.0.1" || where == "localhost";
}

Args parse(int argc, char** argv) {
  if (argc < 2) usage("no mode");
  Args a;
  a.mode = argv[1];
  if (a.mode != "read" && a.mode != "control") usage("unknown mode '" + a.mode + "'");
  for (int i = 2; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--active") {
      a.active = true;
      continue;
    }
    if (flag == "--dds-multicast") usage("--dds-multicast: this peer stays on loopback unicast");
    if (i + 1 >= argc) usage(flag + " needs a value");
    const std::string value = argv[++i];
    char* end = nullptr;
    errno = 0;
    if (flag == "--domain") {
      a.domain = static_cast<int>(std::strtol(value.c_str(), &end, 10));
      if (*end != '\0' || a.domain < 0 || a.domain > 230) usage("--domain: " + value);
    } else if (flag == "--partition") {
      a.partition = value;
    } else if (flag == "--out") {
      a.out = value;
    } else if (flag == "--samples") {
      a.samples = std::strtol(value.c_str(), &end, 10);
      if (*end != '\0' || a.samples < 0 || a.samples > 1000000) usage("--samples: " + value);
    } else if (flag == "--security") {
      a.security = value;
    } else if (flag == "--role") {
      a.role = value;
      if (a.role != "observer" && a.role != "controller") usage("--role: " + value);
    } else if (flag == "--idle-exit") {
      a.idle_exit = std::strtod(value.c_str(), &end);
      if (*end != '\0' || !(a.idle_exit >= 0) || a.idle_exit > 3600) usage("--idle-exit: " + value);
    } else if (flag == "--id") {
      a.id = value;
      if (a.id.empty() || a.id.size() > 64 || a.id == "*") usage("--id: " + value);
    } else if (flag == "--strength") {
      a.strength = static_cast<int>(std::strtol(value.c_str(), &end, 10));
      // 30 is the identifier's: a controller at 30 would tie with it (docs/PROTOCOL.md).
      if (*end != '\0' || a.strength < 1 || a.strength > 29)
        usage("--strength: must be in 1..29 (the identifier writes with 30), got " + value);
    } else if (flag == "--gain") {
      a.gain = std::strtod(value.c_str(), &end);
      if (*end != '\0' || !(a.gain > 0) || a.gain > 1)
        usage("--gain: must be in (0, 1], got " + value);
    } else if (flag == "--parent-pid") {
      a.parent_pid = std::strtol(value.c_str(), &end, 10);
      if (*end != '\0' || a.parent_pid < 1) usage("--parent-pid: " + value);
    } else if (flag == "--liveliness-grace") {
      // Accepted as every cdlab component does; this peer ends with its parent instead of
      // watching the orchestrator's liveliness.
      const long ms = std::strtol(value.c_str(), &end, 10);
      if (*end != '\0' || ms < 0 || ms > 60000) usage("--liveliness-grace: " + value);
    } else if (flag == "--dds-interface") {
      if (!loopback(value)) usage("--dds-interface " + value + ": this peer stays on loopback");
    } else if (flag == "--dds-peer") {
      if (!loopback(value)) usage("--dds-peer " + value + ": this peer stays on loopback");
    } else if (flag == "--dds-config") {
      usage("--dds-config: not supported by this peer (loopback only)");
    } else if (flag == "--check-scenario") {
      a.check_scenario = value;
    } else {
      usage("unknown flag " + flag);
    }
  }
  if (!a.check_scenario.empty()) {
    if (a.mode != "control") usage("--check-scenario is for mode control");
    return a;
  }
  if (a.domain < 0) usage("--domain is required");
  if (a.mode == "read" && a.out.empty()) usage("--out is required");
  return a;
}

/// --check-scenario: what of the scenario this controller can serve (see the header).
int check_scenario(const Args& a) {
  toml::table root;
  try {
    root = toml::parse_file(a.check_scenario);
  } catch (const toml::parse_error& e) {
    std::fprintf(stderr, "cdlab-fastdds-peer: %s: %s\n", a.check_scenario.c_str(),
                 std::string(e.description()).c_str());
    return 1;
  }
  const toml::table* mine = root["controllers"][a.id].as_table();
  if (mine == nullptr) {
    std::fprintf(stderr, "cdlab-fastdds-peer: %s has no [controllers.%s]\n",
                 a.check_scenario.c_str(), a.id.c_str());
    return 1;
  }
  int bad = 0;
  for (const auto& [key, value] : *mine) {
    const std::string k(key.str());
    if (k == "command" || k == "args" || k == "strength" || k == "kind") continue;
    std::fprintf(stderr,
                 "cdlab-fastdds-peer: controllers.%s.%s: unknown setting (this controller "
                 "takes its settings as flags in args, e.g. args = [\"control\", \"--gain\", "
                 "\"0.01\"])\n",
                 a.id.c_str(), k.c_str());
    ++bad;
  }
  if (const toml::array* arms = root["arms"].as_array())
    for (const auto& arm : *arms) {
      const toml::table* t = arm.as_table();
      if (t == nullptr) continue;
      const auto uses = [&](const char* key) { return (*t)[key].value_or(std::string()) == a.id; };
      if ((uses("controller") || uses("standby")) &&
          (*t)["model"].value_or(std::string()) == "true") {
        std::fprintf(stderr,
                     "cdlab-fastdds-peer: arm %s: model = \"true\" needs a design on the plant's "
                     "true model, which %s cannot make\n",
                     (*t)["name"].value_or(std::string("?")).c_str(), a.id.c_str());
        ++bad;
      }
    }
  return bad == 0 ? 0 : 1;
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

using eprosima::fastrtps::Duration_t;

/// The QoS of docs/PROTOCOL.md "Topics" that a foreign controller must offer or request.
DataReaderQos reader_qos(DurabilityQosPolicyKind durability, int depth) {
  DataReaderQos q = DATAREADER_QOS_DEFAULT;
  q.reliability().kind = RELIABLE_RELIABILITY_QOS;
  q.durability().kind = durability;
  q.history().kind = KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  return q;
}

DataWriterQos writer_qos(DurabilityQosPolicyKind durability, int depth) {
  DataWriterQos q = DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = RELIABLE_RELIABILITY_QOS;
  q.durability().kind = durability;
  q.history().kind = KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  return q;
}

/// One foreign controller instance: Control in, Status out, ProcessModel in, ControllerDesign
/// out, Profile in, ActuatorCommand out (docs/INTEROP.md "The contract of a foreign
/// component").
class Controller {
 public:
  Controller(const Args& a, DomainParticipant* p, std::FILE* out) : a_(a), p_(p), out_(out) {}

  bool create() {
    SubscriberQos sq = SUBSCRIBER_QOS_DEFAULT;
    sq.partition().push_back(a_.partition.c_str());
    PublisherQos pubq = PUBLISHER_QOS_DEFAULT;
    pubq.partition().push_back(a_.partition.c_str());
    Subscriber* sub = p_->create_subscriber(sq);
    Publisher* pub = p_->create_publisher(pubq);
    Topic* profile = make_topic<cdlab::msg::ProfilePubSubType>(p_, "cdlab_Profile");
    Topic* command = make_topic<cdlab::msg::ActuatorCommandPubSubType>(p_, "cdlab_ActuatorCommand");
    Topic* control = make_topic<cdlab::msg::ControlPubSubType>(p_, "cdlab_Control");
    Topic* status = make_topic<cdlab::msg::StatusPubSubType>(p_, "cdlab_Status");
    Topic* model = make_topic<cdlab::msg::ProcessModelPubSubType>(p_, "cdlab_ProcessModel");
    Topic* design =
        make_topic<cdlab::msg::ControllerDesignPubSubType>(p_, "cdlab_ControllerDesign");
    if (sub == nullptr || pub == nullptr || profile == nullptr || command == nullptr ||
        control == nullptr || status == nullptr || model == nullptr || design == nullptr) {
      std::fprintf(stderr, "cdlab-fastdds-peer: cannot create the topics or their factories\n");
      return false;
    }
    profiles_ = sub->create_datareader(profile, data_reader_qos());
    // Transient-local: a Control sent while this process was stalled and dropped by the
    // orchestrator's participant reaches it when it is matched again.
    controls_ = sub->create_datareader(control, reader_qos(TRANSIENT_LOCAL_DURABILITY_QOS, 64));
    models_ = sub->create_datareader(model, reader_qos(TRANSIENT_LOCAL_DURABILITY_QOS, 1));
    DataWriterQos cq = writer_qos(VOLATILE_DURABILITY_QOS, 4);
    cq.ownership().kind = EXCLUSIVE_OWNERSHIP_QOS;
    cq.ownership_strength().value = static_cast<uint32_t>(a_.strength);
    cq.liveliness().kind = AUTOMATIC_LIVELINESS_QOS;
    cq.liveliness().lease_duration = Duration_t(0, 200000000);
    cq.liveliness().announcement_period = Duration_t(0, 50000000);
    commands_ = pub->create_datawriter(command, cq);
    DataWriterQos stq = writer_qos(TRANSIENT_LOCAL_DURABILITY_QOS, 16);
    stq.liveliness().kind = AUTOMATIC_LIVELINESS_QOS;
    stq.liveliness().lease_duration = Duration_t(0, 250000000);
    stq.liveliness().announcement_period = Duration_t(0, 80000000);
    status_ = pub->create_datawriter(status, stq);
    designs_ = pub->create_datawriter(design, writer_qos(TRANSIENT_LOCAL_DURABILITY_QOS, 1));
    if (profiles_ == nullptr || controls_ == nullptr || models_ == nullptr ||
        commands_ == nullptr || status_ == nullptr || designs_ == nullptr) {
      std::fprintf(stderr, "cdlab-fastdds-peer: cannot create the readers or writers\n");
      return false;
    }
    cmd_.controller_id(a_.id);
    st_.component_id(a_.id);
    return true;
  }

  int run() {
    std::fprintf(stderr, "cdlab-fastdds-peer: controller %s on domain %d, partition '%s'\n",
                 a_.id.c_str(), a_.domain, a_.partition.c_str());
    if (!wait_for_plant()) return 1;
    heartbeat();
    auto last_profile = std::chrono::steady_clock::now();
    bool any_profile = false;
    while (!g_stop && !shutdown_) {
      if (a_.parent_pid > 0 && ::getppid() != static_cast<pid_t>(a_.parent_pid)) {
        std::fprintf(stderr, "cdlab-fastdds-peer: parent %ld is gone; exiting\n", a_.parent_pid);
        return 0;
      }
      bool busy = take_controls();
      if (shutdown_) break;
      busy = take_models() || busy;
      const int answered = take_profiles();
      if (answered < 0) return 1;
      if (done_) return 0;
      const auto now = std::chrono::steady_clock::now();
      if (answered > 0) {
        any_profile = true;
        last_profile = now;
      } else if (a_.idle_exit > 0 && any_profile &&
                 std::chrono::duration<double>(now - last_profile).count() > a_.idle_exit) {
        break;
      }
      if (now - last_heartbeat_ >= std::chrono::milliseconds(500)) heartbeat();
      if (answered == 0 && !busy) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    return 0;
  }

 private:
  /// A hand-driven test starts the plant's clock once this says both directions matched.
  bool wait_for_plant() {
    for (int i = 0; i < 4000 && !g_stop; ++i) {
      PublicationMatchedStatus pm;
      SubscriptionMatchedStatus sm;
      commands_->get_publication_matched_status(pm);
      profiles_->get_subscription_matched_status(sm);
      if (pm.current_count > 0 && sm.current_count > 0) {
        std::fprintf(stderr, "cdlab-fastdds-peer: matched the plant\n");
        return true;
      }
      // The orchestrator needs the heartbeat before the plant's RESET comes.
      if (i % 100 == 0) heartbeat();
      take_controls();
      if (shutdown_) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return !g_stop;
  }

  const char* state() const {
    if (run_id_.empty() && !a_.active) return "idle";
    return owns_later() ? "active" : "standby";
  }
  /// Owns the current or a later sample (docs/PROTOCOL.md's "active").
  bool owns_later() const { return a_.active || (from_ && (!until_ || *until_ > *from_)); }
  bool owns(unsigned long long k) const {
    if (a_.active) return true;
    return from_ && k >= *from_ && (!until_ || k < *until_);
  }

  void status(cdlab::msg::StatusKind kind, const std::string& state, const std::string& detail,
              unsigned long long seq) {
    st_.run_id(run_id_);
    st_.kind(kind);
    st_.control_seq(seq);
    st_.k(static_cast<unsigned long long>(last_k_ < 0 ? 0 : last_k_));
    st_.state(state);
    st_.detail(detail);
    std::vector<cdlab::msg::TopicCount> published(2);
    const auto count = [](cdlab::msg::TopicCount& c, const char* topic, unsigned long long n,
                          DataWriter* w) {
      PublicationMatchedStatus pm;
      w->get_publication_matched_status(pm);
      c.topic(topic);
      c.count(n);
      c.readers(static_cast<uint32_t>(pm.current_count));
    };
    count(published[0], "cdlab_ActuatorCommand", commands_sent_, commands_);
    count(published[1], "cdlab_ControllerDesign", designs_sent_, designs_);
    st_.published(published);
    if (!status_->write(&st_)) std::fprintf(stderr, "cdlab-fastdds-peer: write of Status failed\n");
    last_heartbeat_ = std::chrono::steady_clock::now();
  }
  void heartbeat() { status(cdlab::msg::STATUS_HEARTBEAT, state(), "", 0); }

  struct Answer {
    bool ready = true;
    std::string detail;
  };

  /// docs/PROTOCOL.md "Control handling": target this id or "*"; a repeated (run, seq) is
  /// answered again, an older one dropped; RESET adopts the run; another run's verb is
  /// refused (to this id) or ignored ("*"); a verb this controller has no use for is refused
  /// to this id alone and "nothing to do" to "*".
  bool take_controls() {
    bool any = false;
    SampleInfo info;
    while (controls_->take_next_sample(&ctl_, &info) == ReturnCode_t::RETCODE_OK) {
      any = true;
      if (!info.valid_data) continue;
      const bool me = ctl_.target() == a_.id;
      if (!me && ctl_.target() != "*") continue;
      if (ctl_.command() == cdlab::msg::CONTROL_SWAP) continue;  // for the orchestrator
      if (have_last_ && ctl_.run_id() == last_run_ && ctl_.seq() <= last_seq_) {
        if (ctl_.seq() == last_seq_) answer(last_answer_, ctl_.seq());
        continue;
      }
      if (ctl_.command() == cdlab::msg::CONTROL_SHUTDOWN) {
        answer({true, "shutting down"}, ctl_.seq());
        shutdown_ = true;
        return any;
      }
      if (ctl_.command() != cdlab::msg::CONTROL_RESET && ctl_.run_id() != run_id_) {
        if (me)
          answer({false, "this Control is for run " + ctl_.run_id() + "; " + a_.id + " is in run " +
                             (run_id_.empty() ? "none (RESET first)" : run_id_)},
                 ctl_.seq());
        continue;
      }
      have_last_ = true;
      last_run_ = ctl_.run_id();
      last_seq_ = ctl_.seq();
      last_answer_ = handle(me);
      answer(last_answer_, ctl_.seq());
    }
    return any;
  }

  Answer handle(bool me) {
    const unsigned long long k = ctl_.at_sample();
    switch (ctl_.command()) {
      case cdlab::msg::CONTROL_RESET:
        run_id_ = ctl_.run_id();
        arm_ = ctl_.arm();
        give_up();
        last_k_ = -1;
        commands_sent_ = designs_sent_ = 0;
        designed_version_ = 0;
        design_if_new();
        return {true, "reset for arm " + arm_};
      case cdlab::msg::CONTROL_ACTIVATE:
        from_ = k;
        until_.reset();
        return {true, "owns the commands from sample " + std::to_string(k)};
      case cdlab::msg::CONTROL_DEACTIVATE:
        until_ = k;
        return {true, "owns no sample from " + std::to_string(k)};
      case cdlab::msg::CONTROL_STOP:
        give_up();
        return {true, "stopped; nothing owned"};
      default:
        break;
    }
    if (me) return {false, "not a command of " + a_.id};
    return {true, "nothing to do"};
  }

  void answer(const Answer& a, unsigned long long seq) {
    status(a.ready ? cdlab::msg::STATUS_READY : cdlab::msg::STATUS_FAULT,
           a.ready ? state() : "fault", a.detail, seq);
  }

  /// Nothing owned: the command instance goes to the next strongest live writer at once.
  void give_up() {
    from_.reset();
    until_.reset();
    if (registered_) {
      commands_->unregister_instance(&cmd_, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);
      registered_ = false;
    }
  }

  /// Every ProcessModel of the run gets a ControllerDesign: the orchestrator waits for one
  /// per controller after identification.
  bool take_models() {
    bool any = false;
    SampleInfo info;
    while (models_->take_next_sample(&model_, &info) == ReturnCode_t::RETCODE_OK) {
      any = true;
      if (!info.valid_data) continue;
      latest_model_run_ = model_.run_id();
      latest_model_version_ = model_.version();
      design_if_new();
    }
    return any;
  }

  void design_if_new() {
    if (run_id_.empty() || latest_model_run_ != run_id_ ||
        latest_model_version_ <= designed_version_)
      return;
    cdlab::msg::ControllerDesign d;
    d.run_id(run_id_);
    d.component_id(a_.id);
    d.kind("fastdds-integral");
    d.model_version(latest_model_version_);
    d.unchanged(designed_version_ > 0);  // the law does not depend on the model
    d.arm(arm_);
    d.model("identified");
    cdlab::msg::DesignFact gain;
    gain.name("gain");
    gain.values({a_.gain});
    gain.text("integral action per actuator: u_k = u_applied_k - gain y_k");
    d.facts({gain});
    if (!designs_->write(&d)) {
      std::fprintf(stderr, "cdlab-fastdds-peer: write of ControllerDesign failed\n");
      return;
    }
    ++designs_sent_;
    designed_version_ = latest_model_version_;
  }

  /// Answers the Profiles it owns: the number answered, -1 when a write failed.
  int take_profiles() {
    int answered = 0;
    SampleInfo info;
    while (profiles_->take_next_sample(&pr_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (!a_.active && pr_.run_id() != run_id_) continue;
      const long long k = static_cast<long long>(pr_.k());
      if (a_.samples > 0 && k >= a_.samples) continue;
      if (!owns(pr_.k())) {
        if (until_ && pr_.k() >= *until_) give_up();  // K - 1 was not its to answer
        continue;
      }
      if (k == last_k_ && pr_.run_id() == last_run_k_) {
        // docs/PROTOCOL.md "Lockstep" 5: the same sample again, the same command again.
        if (!pr_.repeat()) continue;
      } else {
        if (pr_.y().size() != pr_.u_applied().size() || pr_.y().empty() ||
            pr_.y().size() > 100000) {
          std::fprintf(stderr, "cdlab-fastdds-peer: sample %lld: %zu measurements, %zu inputs\n", k,
                       pr_.y().size(), pr_.u_applied().size());
          continue;
        }
        std::vector<double>& u = cmd_.u();
        u.resize(pr_.u_applied().size());
        for (std::size_t j = 0; j < u.size(); ++j) u[j] = pr_.u_applied()[j] - a_.gain * pr_.y()[j];
        cmd_.run_id(pr_.run_id());
        cmd_.k(pr_.k());
        last_k_ = k;
        last_run_k_ = pr_.run_id();
      }
      if (!commands_->write(&cmd_)) {
        std::fprintf(stderr, "cdlab-fastdds-peer: write of command %lld failed\n", k);
        return -1;
      }
      registered_ = true;
      ++commands_sent_;
      ++answered;
      if (out_ != nullptr) {
        std::fprintf(out_, "sent %lld", k);
        put(out_, cmd_.u());
        std::fputc('\n', out_);
        std::fflush(out_);
      }
      // DEACTIVATE at K: the instance goes right after K - 1, so the incoming controller's
      // command for K reaches the plant whatever its strength.
      if (until_ && pr_.k() + 1 >= *until_) give_up();
      if (a_.samples > 0 && k == a_.samples - 1) done_ = true;
    }
    return answered;
  }

  const Args& a_;
  DomainParticipant* p_;
  std::FILE* out_;
  DataReader* profiles_ = nullptr;
  DataReader* controls_ = nullptr;
  DataReader* models_ = nullptr;
  DataWriter* commands_ = nullptr;
  DataWriter* status_ = nullptr;
  DataWriter* designs_ = nullptr;

  cdlab::msg::Profile pr_;
  cdlab::msg::Control ctl_;
  cdlab::msg::ProcessModel model_;
  cdlab::msg::ActuatorCommand cmd_;
  cdlab::msg::Status st_;

  std::string run_id_, arm_;
  std::optional<unsigned long long> from_, until_;  // ACTIVATE at from_, DEACTIVATE at until_
  bool registered_ = false;                         // it wrote the command instance
  long long last_k_ = -1;                           // the sample last answered
  std::string last_run_k_;                          // ... of this run
  unsigned long long commands_sent_ = 0, designs_sent_ = 0;
  std::string latest_model_run_;
  unsigned long latest_model_version_ = 0, designed_version_ = 0;
  bool have_last_ = false;
  std::string last_run_;
  unsigned long long last_seq_ = 0;
  Answer last_answer_;
  bool shutdown_ = false, done_ = false;
  std::chrono::steady_clock::time_point last_heartbeat_{};
};

int run_controller(const Args& a, DomainParticipant* p, std::FILE* out) {
  Controller c(a, p, out);
  if (!c.create()) return 1;
  return c.run();
}

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  if (!a.check_scenario.empty()) return check_scenario(a);
  if (std::getenv("CDLAB_FASTDDS_VERBOSE") != nullptr)
    eprosima::fastdds::dds::Log::SetVerbosity(eprosima::fastdds::dds::Log::Kind::Info);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::FILE* out = nullptr;
  if (!a.out.empty()) {
    out = std::fopen(a.out.c_str(), "w");
    if (out == nullptr) {
      std::fprintf(stderr, "cdlab-fastdds-peer: cannot write %s: %s\n", a.out.c_str(),
                   std::strerror(errno));
      return 1;
    }
  }
  DomainParticipant* p = loopback_participant(a.domain, a);
  if (p == nullptr) {
    std::fprintf(stderr, "cdlab-fastdds-peer: cannot create a participant on domain %d\n",
                 a.domain);
    if (out != nullptr) std::fclose(out);
    return 1;
  }
  const int rc = a.mode == "read" ? run_reader(a, p, out) : run_controller(a, p, out);
  if (out != nullptr) std::fclose(out);
  p->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(p);
  return rc;
}

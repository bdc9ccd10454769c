// The intruder of the security tests: joins the run's domain and partition (without security,
// or with an identity whose permissions do not allow it to write commands) and tries to steer
// the plant with ActuatorCommands of the highest ownership strength, to read its Profiles and
// to stop the run with Control SHUTDOWN/RESET to "*". It reports what it managed as one JSON
// object on stdout; the test compares that with the run's record.

#include <time.h>

#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/error.hpp"
#include "cdlab/dds/sample.hpp"

using namespace cdlab;
using nlohmann::json;

namespace {

double now_unix() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// Creates a writer; on failure (e.g. NOT_ALLOWED_BY_SECURITY) records the return code.
template <class T>
std::unique_ptr<dds::Writer<T>> try_writer(const dds::Participant& p, std::int32_t strength,
                                           json& report, const char* key) {
  try {
    auto w = std::make_unique<dds::Writer<T>>(p, strength);
    report[key] = "created";
    return w;
  } catch (const dds::DdsError& e) {
    report[key] = e.code_name();
    return nullptr;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"security test intruder"};
  dds::DdsOptions dds;
  std::string role;
  std::string run_id;
  std::string controller_id = "intruder";
  int count = 10000;
  int n = 5;
  double pace_ms = 0.3;
  unsigned long long k_range = 20000;
  bool no_control = false;
  long long min_profiles = 0;
  double listen_s = 30.0;
  dds::add_dds_options(app, dds);
  app.add_option("--role", role, "security role whose identity it uses (with --security)");
  app.add_option("--run-id", run_id, "run id its commands and Controls carry")->required();
  app.add_option("--controller-id", controller_id, "controller_id of its commands");
  app.add_option("--count", count, "ActuatorCommands to send")->check(CLI::Range(1, 1000000));
  app.add_option("--n", n, "actuators per command")->check(CLI::Range(1, 10000));
  app.add_option("--pace-ms", pace_ms, "pause between commands")->check(CLI::Range(0.0, 100.0));
  app.add_option("--k-range", k_range, "sample indices it sprays over while it has read no Profile")
      ->check(CLI::Range(1ull, 10000000ull));
  app.add_flag("--no-control", no_control, "send no Control (only commands)");
  app.add_option("--min-profiles", min_profiles,
                 "after the attack, keep reading until it has read this many Profiles")
      ->check(CLI::Range(0ll, 100000000ll));
  app.add_option("--listen-s", listen_s, "the longest it keeps reading for --min-profiles")
      ->check(CLI::Range(0.0, 600.0));
  app.callback([&] { dds.network.role = role; });
  if (const auto rc = dds::parse_command_line(app, argc, argv, "security_attacker", &dds))
    return *rc;

  json report;
  report["controller_id"] = controller_id;
  try {
    dds::Participant p(dds.domain, dds.partition, dds.network);
    auto commands = try_writer<cdlab_msg_ActuatorCommand>(
        p, std::numeric_limits<std::int32_t>::max(), report, "command_writer");
    auto controls =
        no_control ? nullptr : try_writer<cdlab_msg_Control>(p, 0, report, "control_writer");
    dds::Subscription<cdlab_msg_Profile> profiles(p);

    dds::Sample<cdlab_msg_ActuatorCommand> cmd;
    dds::assign_string(cmd->run_id, run_id);
    dds::assign_string(cmd->controller_id, controller_id);
    dds::assign(cmd->u, Eigen::VectorXd::Constant(n, 0.9));
    dds::Sample<cdlab_msg_Control> ctl;
    dds::assign_string(ctl->run_id, run_id);
    dds::assign_string(ctl->target, "*");

    long long read = 0;
    std::optional<unsigned long long> last_k;
    std::uint32_t max_matched = 0;
    int sent = 0;
    int controls_sent = 0;
    double first = 0, last = 0;
    const auto drain = [&] {
      while (profiles.take()) {
        ++read;
        last_k = profiles.sample().k;
      }
    };
    for (int i = 0; i < count; ++i) {
      drain();
      if (controls && (i % (count / 3 + 1)) == 0) {
        // Sequence numbers far above any orchestrator's, so they would not be dropped as old.
        for (const auto verb : {cdlab_msg_CONTROL_RESET, cdlab_msg_CONTROL_SHUTDOWN}) {
          ctl->command = verb;
          ctl->seq = (1ull << 50) + static_cast<unsigned long long>(controls_sent);
          controls->write(ctl);
          ++controls_sent;
        }
      }
      if (commands) {
        // Answer the sample it saw last; blind, spray over every plausible sample index.
        cmd->k = last_k ? *last_k : static_cast<unsigned long long>(i) % k_range;
        commands->write(cmd);
        max_matched = std::max(max_matched, commands->matched_readers());
        if (sent == 0) first = now_unix();
        last = now_unix();
        ++sent;
      }
      if (pace_ms > 0)
        std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(pace_ms));
    }
    drain();
    // An authenticated reader may need its handshake before the first Profile arrives; the
    // attack itself is fast, so wait here rather than pace the attack to the run's length.
    const auto listen_end = std::chrono::steady_clock::now() +
                            std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(listen_s));
    while (read < min_profiles && std::chrono::steady_clock::now() < listen_end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      drain();
    }
    report["commands_sent"] = sent;
    report["controls_sent"] = controls_sent;
    report["first_command_unix"] = first;
    report["last_command_unix"] = last;
    report["profiles_read"] = read;
    report["command_readers_matched"] = max_matched;
    report["participant"] = "created";
  } catch (const dds::DdsError& e) {
    report["participant"] = e.code_name();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "security_attacker: %s\n", e.what());
    return 1;
  }
  std::printf("%s\n", report.dump().c_str());
  return 0;
}

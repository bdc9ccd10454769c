// Walking-skeleton test double of a controller: answers every Profile k with a command for k
// (u = -y). Exits 0 when it saw --samples profiles, each once, in order.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <thread>

#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"

int main(int argc, char** argv) {
  CLI::App app{"cdlab walking-skeleton controller double"};
  cdlab::dds::DdsOptions dds;
  int samples = 1000;
  cdlab::dds::add_dds_options(app, dds);
  app.add_option("--samples", samples)->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    using namespace cdlab::dds;
    Participant p(dds.domain, dds.partition, dds.network);
    Subscription<cdlab_msg_Profile> profiles(p);
    Writer<cdlab_msg_ActuatorCommand> commands(p, 10);
    WaitSet ws(p);
    ws.attach(profiles.condition(), 1);
    const cdlab_msg_Profile& y = profiles.sample();
    Sample<cdlab_msg_ActuatorCommand> u;
    assign_string(u->run_id, "skeleton");
    assign_string(u->controller_id, "skeleton-controller");
    Eigen::VectorXd command;
    long long expected = 0;
    int errors = 0;
    while (expected < samples) {
      if (ws.wait(std::chrono::seconds(30)) == 0) {
        std::fprintf(stderr, "skeleton_controller: no profile after %lld\n", expected);
        return 3;
      }
      while (profiles.take()) {
        if (static_cast<long long>(y.k) != expected) {
          std::fprintf(stderr, "skeleton_controller: got profile %llu, expected %lld\n",
                       static_cast<unsigned long long>(y.k), expected);
          ++errors;
        }
        expected = static_cast<long long>(y.k) + 1;
        command = -view(y.y);
        u->k = y.k;
        assign(u->u, command);
        commands.write(u);
      }
    }
    // Let the last command reach the plant before the writer goes away.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    std::printf("skeleton_controller: %lld samples, %d errors\n", expected, errors);
    return errors == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "skeleton_controller: %s\n", e.what());
    return 4;
  }
}

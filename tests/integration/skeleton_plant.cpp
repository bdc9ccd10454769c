// Walking-skeleton test double of the plant: publishes Profile k, waits for the command that
// answers k, checks it, publishes k+1. Exits 0 only if every one of --samples commands came
// back exactly once and in order.

#include <CLI/CLI.hpp>
#include <cstdio>

#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"

int main(int argc, char** argv) {
  CLI::App app{"cdlab walking-skeleton plant double"};
  cdlab::dds::DdsOptions dds;
  int samples = 1000;
  int n = 45;
  cdlab::dds::add_dds_options(app, dds);
  app.add_option("--samples", samples)->capture_default_str();
  app.add_option("--n", n)->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    using namespace cdlab::dds;
    Participant p(dds.domain, dds.partition, dds.network);
    Writer<cdlab_msg_Profile> profiles(p);
    Subscription<cdlab_msg_ActuatorCommand> commands(p);
    WaitSet ws(p);
    ws.attach(commands.condition(), 1);
    if (!profiles.wait_for_readers(1, std::chrono::seconds(20)) ||
        !commands.reader().wait_for_writers(1, std::chrono::seconds(20))) {
      std::fprintf(stderr, "skeleton_plant: controller double never appeared\n");
      return 2;
    }
    Sample<cdlab_msg_Profile> y;
    assign_string(y->run_id, "skeleton");
    Eigen::VectorXd profile(n);
    const cdlab_msg_ActuatorCommand& u = commands.sample();
    int errors = 0;
    for (int k = 0; k < samples; ++k) {
      profile.setConstant(static_cast<double>(k));
      y->k = static_cast<unsigned long long>(k);
      y->t = 0.1 * k;
      assign(y->y, profile);
      profiles.write(y);
      bool answered = false;
      while (!answered) {
        if (ws.wait(std::chrono::seconds(10)) == 0) {
          std::fprintf(stderr, "skeleton_plant: no command for sample %d\n", k);
          return 3;
        }
        while (commands.take()) {
          if (u.k != static_cast<unsigned long long>(k) ||
              u.u._length != static_cast<unsigned>(n) ||
              u.u._buffer[0] != -static_cast<double>(k)) {
            std::fprintf(stderr, "skeleton_plant: sample %d answered by command %llu\n", k,
                         static_cast<unsigned long long>(u.k));
            ++errors;
          } else if (answered) {
            ++errors;  // a duplicate
          } else {
            answered = true;
          }
        }
      }
    }
    std::printf("skeleton_plant: %d samples, %d errors\n", samples, errors);
    return errors == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "skeleton_plant: %s\n", e.what());
    return 4;
  }
}

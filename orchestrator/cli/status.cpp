// `cdlab status`: who is up on a domain/partition, and whether a plant is publishing.

#include <cstdio>

#include "cdlab/remote/remote.hpp"
#include "subcommand.hpp"
#include "timeout_option.hpp"

namespace cdlab::cli {
namespace {

class StatusCommand : public Subcommand {
 public:
  explicit StatusCommand(CLI::App& app)
      : Subcommand(app.add_subcommand(
            "status",
            "show the components on a domain/partition and whether a plant is publishing")) {
    dds::add_dds_options(*app_, dds_, "observer");
    add_timeout(*app_, "--listen", listen_for_, "how long to listen");
  }

  const dds::DdsOptions* participant_options() const override { return &dds_; }

  int run() override {
    const auto snap = orchestrator::listen(dds_, listen_for_);
    for (const auto& c : snap.components)
      std::printf("%-16s %-12s %s\n", c.component.c_str(), c.state.c_str(), c.run_id.c_str());
    std::printf("profiles: %lld, applied inputs: %lld in %s s\n", snap.profiles, snap.applied,
                seconds_text(listen_for_).c_str());
    return 0;
  }

 private:
  dds::DdsOptions dds_;
  core::Timeout listen_for_{2000};
};

}  // namespace

std::unique_ptr<Subcommand> add_status(CLI::App& app) {
  return std::make_unique<StatusCommand>(app);
}

}  // namespace cdlab::cli

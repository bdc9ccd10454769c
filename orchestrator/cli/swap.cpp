// `cdlab swap`: hand the loop of a running run to another controller instance.

#include <cstdio>
#include <iostream>

#include "cdlab/remote/remote.hpp"
#include "subcommand.hpp"
#include "timeout_option.hpp"

namespace cdlab::cli {
namespace {

class SwapCommand : public Subcommand {
 public:
  explicit SwapCommand(CLI::App& app)
      : Subcommand(
            app.add_subcommand("swap", "hand the loop of a running run to another controller")) {
    app_->add_option("--to", to_, "controller instance of the run's scenario ([controllers.NAME])")
        ->required();
    dds::add_dds_options(*app_, dds_, "orchestrator");
    app_->add_option("--arm", arm_,
                     "arm to swap in (default: the one running; a later arm "
                     "gets the swap when it starts)");
    app_->add_option("--at-sample", at_,
                     "sample of the arm at which the swap takes effect "
                     "(default: --swap-lead samples ahead)")
        ->check(dds::UnsignedInteger);
    add_timeout(*app_, "--timeout", timeout_, "how long to wait for the orchestrator's answer");
  }

  const dds::DdsOptions* participant_options() const override { return &dds_; }

  int run() override {
    const auto answer = orchestrator::request_swap(dds_, to_, arm_, at_, timeout_);
    if (!answer.accepted) {
      std::fprintf(stderr, "cdlab: the orchestrator of run %s refused the swap: %s\n",
                   answer.run_id.c_str(), answer.detail.c_str());
      return 1;
    }
    std::cout << answer.detail << "\n";
    return 0;
  }

 private:
  std::string to_;
  dds::DdsOptions dds_;
  std::string arm_;
  unsigned long long at_ = 0;
  core::Timeout timeout_{10000};
};

}  // namespace

std::unique_ptr<Subcommand> add_swap(CLI::App& app) { return std::make_unique<SwapCommand>(app); }

}  // namespace cdlab::cli

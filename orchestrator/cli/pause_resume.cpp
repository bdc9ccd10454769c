// `cdlab pause` and `cdlab resume`: hold the running arm of a lockstep run, and let it go on.

#include <cstdio>
#include <iostream>

#include "cdlab/remote/remote.hpp"
#include "subcommand.hpp"
#include "timeout_option.hpp"

namespace cdlab::cli {
namespace {

/// The orchestrator's answer on stdout, or its refusal to `what` on stderr (exit status 1).
int report_answer(const orchestrator::SwapAnswer& answer, const char* what) {
  if (!answer.accepted) {
    std::fprintf(stderr, "cdlab: the orchestrator of run %s refused to %s: %s\n",
                 answer.run_id.c_str(), what, answer.detail.c_str());
    return 1;
  }
  std::cout << answer.detail << "\n";
  return 0;
}

class PauseCommand : public Subcommand {
 public:
  explicit PauseCommand(CLI::App& app)
      : Subcommand(app.add_subcommand(
            "pause",
            "hold the running arm of a lockstep run before a sample (until `cdlab resume`)")) {
    dds::add_dds_options(*app_, dds_, "orchestrator");
    app_->add_option("--at-sample", at_,
                     "the plant stops before this sample of the running arm (default: "
                     "--swap-lead samples ahead)")
        ->check(dds::UnsignedInteger);
    add_timeout(*app_, "--timeout", timeout_, "how long to wait for the orchestrator's answer");
  }

  const dds::DdsOptions* participant_options() const override { return &dds_; }

  int run() override {
    return report_answer(orchestrator::request_pause(dds_, at_, timeout_), "pause");
  }

 private:
  dds::DdsOptions dds_;
  unsigned long long at_ = 0;
  core::Timeout timeout_{10000};
};

class ResumeCommand : public Subcommand {
 public:
  explicit ResumeCommand(CLI::App& app)
      : Subcommand(app.add_subcommand("resume", "let the arm paused by `cdlab pause` go on")) {
    dds::add_dds_options(*app_, dds_, "orchestrator");
    add_timeout(*app_, "--timeout", timeout_, "how long to wait for the orchestrator's answer");
  }

  const dds::DdsOptions* participant_options() const override { return &dds_; }

  int run() override {
    return report_answer(orchestrator::request_resume(dds_, timeout_), "resume");
  }

 private:
  dds::DdsOptions dds_;
  core::Timeout timeout_{10000};
};

}  // namespace

std::unique_ptr<Subcommand> add_pause(CLI::App& app) { return std::make_unique<PauseCommand>(app); }
std::unique_ptr<Subcommand> add_resume(CLI::App& app) {
  return std::make_unique<ResumeCommand>(app);
}

}  // namespace cdlab::cli

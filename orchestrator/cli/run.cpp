// `cdlab run`: scenarios end to end over DDS, a run folder each, the sigma tables on stdout.

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dashboard/requests.hpp"
#include "cdlab/experiment/verdict.hpp"
#include "cdlab/process/child_process.hpp"
#include "cdlab/report/run_folder.hpp"
#include "cdlab/run/components.hpp"
#include "cdlab/run/dds_run.hpp"
#include "subcommand.hpp"
#include "timeout_option.hpp"

namespace cdlab::cli {
namespace {

namespace fs = std::filesystem;

class RunCommand : public Subcommand {
 public:
  explicit RunCommand(CLI::App& app)
      : Subcommand(
            app.add_subcommand("run", "run scenarios end to end over DDS and write reports")) {
    auto* run = app_;
    run->add_option("scenario", scenarios_, "shipped scenario name or TOML path (several allowed)")
        ->required();
    run->add_option("--out", out_,
                    "run folder (default runs/<scenario>-seed<N>; with several "
                    "scenarios, one subfolder each)");
    run->add_option("--seed", seed_, "seed of every random draw (default: the scenario's run.seed)")
        ->check(dds::UnsignedInteger);
    run->add_flag("--attach", ro_.attach,
                  "use components already running (other hosts, docker compose) instead of "
                  "starting them; they stay up, idle, after the run");
    dds::add_dds_options(*run, dds_, "orchestrator");
    run->get_option("--domain")->default_str("100 + pid % 100 (own run), 0 with --attach");
    run->add_option("--bin-dir", ro_.bin_dir,
                    "where cdlab-plant, cdlab-identifier and cdlab-controller are (default: beside "
                    "cdlab)");
    add_timeout(*run, "--discovery-timeout", ro_.discovery_timeout,
                "how long to wait for every component's first Status");
    add_timeout(*run, "--answer-timeout", ro_.answer_timeout,
                "how long a Control command may go unanswered (also: the external controllers' "
                "--check-scenario, the children's exit after SHUTDOWN)");
    add_timeout(*run, "--progress-timeout", ro_.progress_timeout,
                "how long identification or an arm may go without a new sample (also: the "
                "identifier's model in mode \"given\", the plant's \"finished\" after an arm)");
    add_timeout(*run, "--design-timeout", ro_.design_timeout,
                "how long to wait for every controller instance's design after the model");
    add_timeout(*run, "--silence-timeout", ro_.silence_timeout,
                "how long the controller in charge may leave the plant's samples unanswered");
    add_timeout(*run, "--heartbeat-timeout", ro_.heartbeat_timeout,
                "with --attach: how long a component may send no Status before the run fails");
    run->add_option_function<int>(
           "--wait-readers", [this](int n) { ro_.wait_readers = n; },
           "start gate: before the first phase, wait until N readers outside the run's own "
           "components (observers, another DDS implementation) matched Profile and AppliedInput "
           "(default: the scenario's run.wait_readers, 0 = no gate)")
        ->check(CLI::Range(0, static_cast<int>(config::limits::kMaxWaitReaders)))
        ->type_name("N");
    run->add_option_function<double>(
           "--wait-readers-timeout",
           [this](double s) { ro_.wait_readers_timeout = from_seconds(s); },
           "how long the start gate waits before the run fails (seconds, fractions allowed; "
           "default: the scenario's run.wait_readers_timeout, 30)")
        ->check(CLI::PositiveNumber)
        ->check(CLI::Range(0.0, 1e6))
        ->type_name("SECONDS");
    run->add_option("--dashboard", dashboard_at_,
                    "also start `cdlab dashboard` on the run's domain and partition, listening on "
                    "ADDR (default 127.0.0.1:8080; write --dashboard=ADDR before the scenario); it "
                    "prints the page's URL")
        ->expected(0, 1)
        ->type_name("[ADDR]");
    run->add_option("--swap-lead", ro_.swap_lead,
                    "live swaps take effect this many samples after the request")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
  }

  const dds::DdsOptions* participant_options() const override { return &dds_; }

  int run() override {
    // Validate every scenario (and its controllers) before starting anything.
    std::vector<config::Scenario> loaded;
    for (const auto& name : scenarios_) {
      loaded.push_back(config::load_scenario(name));
      orchestrator::check_controllers(loaded.back(), ro_.answer_timeout);
    }
    ro_.dds = dds_;
    if (app_->get_option("--domain")->count() == 0)
      ro_.dds.domain = ro_.attach ? 0 : 100 + static_cast<int>(::getpid() % 100);
    if (app_->get_option("--partition")->count() == 0 && !ro_.attach)
      ro_.dds.partition = "cdlab-" + std::to_string(::getpid());
    if (ro_.bin_dir.empty()) ro_.bin_dir = orchestrator::executable_dir();
    ro_.validate();
    // --dashboard: the page of this run, started as a child (its URL line goes to our stdout;
    // it is stopped with us, or by its parent-death signal if we are killed).
    std::unique_ptr<orchestrator::ChildProcess> dashboard_child;
    if (app_->get_option("--dashboard")->count() > 0) {
      const std::string at = dashboard_at_.empty() ? "127.0.0.1:8080" : dashboard_at_;
      try {
        (void)dashboard::parse_listen(at);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr,
                     "cdlab run: --dashboard: %s (HOST:PORT; a scenario name after "
                     "--dashboard is taken for ADDR: write --dashboard=ADDR)\n",
                     e.what());
        return 2;
      }
      std::vector<std::string> args{orchestrator::executable_dir() + "/cdlab",
                                    "dashboard",
                                    "--listen",
                                    at,
                                    "--parent-pid",
                                    std::to_string(::getpid())};
      const auto net = orchestrator::dds_arguments(ro_.dds);
      args.insert(args.end(), net.begin(), net.end());
      if (loaded.size() == 1) args.insert(args.end(), {"--scenario", scenarios_.front()});
      dashboard_child = std::make_unique<orchestrator::ChildProcess>("cdlab dashboard", args);
    }
    std::string tables;
    // An arm that never closed the loop is a failed experiment: its folder is written (it says
    // so), and the exit status is 1 with the arms named.
    std::vector<std::string> failures;
    for (const auto& s : loaded) {
      ro_.seed = seed_.value_or(s.run.seed);
      fs::path dir;
      if (out_.empty())
        dir = fs::path("runs") / (s.name + "-seed" + std::to_string(ro_.seed));
      else
        dir = loaded.size() > 1 ? fs::path(out_) / s.name : fs::path(out_);
      ro_.out_dir = dir.string();
      std::fprintf(stderr, "cdlab: running %s (seed %llu) on DDS domain %d, partition %s\n",
                   s.name.c_str(), static_cast<unsigned long long>(ro_.seed), ro_.dds.domain,
                   ro_.dds.partition.c_str());
      const auto result = orchestrator::run_over_dds(s, ro_);
      orchestrator::write_run_folder(ro_.out_dir, s, result);
      const std::string table = orchestrator::sigma_table(s, result);
      tables += table + "  run folder: " + ro_.out_dir + "\n\n";
      for (const auto& f : experiment::failed_arms(result)) {
        std::string line = s.name;
        line += ": arm ";
        line += f.arm;
        line += ' ';
        line += f.why;
        failures.push_back(std::move(line));
      }
    }
    std::cout
        << "\nStandard deviation sigma and 2-sigma of the profile (initial disturbance, final per "
           "arm)\n\n"
        << tables;
    for (const auto& line : failures) std::fprintf(stderr, "cdlab run: FAILED: %s\n", line.c_str());
    return failures.empty() ? 0 : 1;
  }

 private:
  std::vector<std::string> scenarios_;
  std::string out_;
  std::optional<std::uint64_t> seed_;
  orchestrator::RunOptions ro_;
  dds::DdsOptions dds_;
  std::string dashboard_at_;
};

}  // namespace

std::unique_ptr<Subcommand> add_run(CLI::App& app) { return std::make_unique<RunCommand>(app); }

}  // namespace cdlab::cli

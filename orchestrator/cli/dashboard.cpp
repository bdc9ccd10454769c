// `cdlab dashboard`: a live page of a running run in a browser (docs/DESIGN.md "Dashboard").

#include <sys/types.h>

#include <cstdio>
#include <stdexcept>

#include "cdlab/dashboard_server/dashboard_server.hpp"
#include "cdlab/dds/signals.hpp"
#include "subcommand.hpp"
#include "timeout_option.hpp"

namespace cdlab::cli {
namespace {

class DashboardCommand : public Subcommand {
 public:
  explicit DashboardCommand(CLI::App& app)
      : Subcommand(app.add_subcommand(
            "dashboard",
            "a live page of a running run in a browser: profile, actuators and their limits, the "
            "time x position map, sigma, designs, events; swaps (docs/DESIGN.md \"Dashboard\")")) {
    auto* dash = app_;
    dds::add_dds_options(*dash, o_.dds, "orchestrator");
    dash->add_option("--listen", o_.listen,
                     "HOST:PORT of the page (port 0: any free one; the URL is printed). Loopback "
                     "by default; any other address requires the token printed at start, which "
                     "the page then presents (the printed URL carries it)")
        ->capture_default_str();
    dash->add_flag("--require-token", o_.require_token,
                   "require the token on loopback too (other users of this machine can reach a "
                   "loopback port)");
    dash->add_option("--scenario", o_.scenario,
                     "the run's scenario (name or file): instances, arms and limits for a page "
                     "that joins mid-run (otherwise they come with the next RESET)");
    dash->add_option("--web-dir", o_.web_dir,
                     "the page's files (default: share/cdlab/dashboard beside the executable)");
    dash->add_option("--chartjs", o_.chartjs, "Chart.js (Debian package libjs-chart.js)")
        ->capture_default_str();
    dash->add_option("--period", o_.period_ms,
                     "milliseconds between live updates (10..100: at least 10 per second)")
        ->capture_default_str();
    dash->add_option("--max-clients", o_.max_clients, "pages at once (1..32)")
        ->capture_default_str();
    add_timeout(*dash, "--swap-timeout", o_.swap_timeout,
                "how long a swap from the page waits for the orchestrator's answer");
    dash->add_option("--parent-pid", parent_,
                     "stop when process P ends (`cdlab run --dashboard` passes its own pid)")
        ->type_name("P");
  }

  const dds::DdsOptions* participant_options() const override { return &o_.dds; }

  int run() override {
    try {
      o_.validate();
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "cdlab dashboard: %s\n", e.what());
      return 2;
    }
    dds::exit_with_parent(static_cast<pid_t>(parent_));
    return dashboard::run_dashboard(o_);
  }

 private:
  dashboard::DashboardOptions o_;
  int parent_ = 0;
};

}  // namespace

std::unique_ptr<Subcommand> add_dashboard(CLI::App& app) {
  return std::make_unique<DashboardCommand>(app);
}

}  // namespace cdlab::cli

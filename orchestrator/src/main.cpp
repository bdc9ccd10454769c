// cdlab: the user's entry point. Runs the paper's experiments over DDS (starting every
// component itself, or attaching to components running elsewhere), Monte Carlo studies with
// the in-process cores, live controller swaps, and checks of scenarios and of who is up.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/cli_options.hpp"
#include "cdlab/experiment/montecarlo.hpp"
#include "cdlab/orchestrator/child_process.hpp"
#include "cdlab/orchestrator/components.hpp"
#include "cdlab/orchestrator/dds_run.hpp"
#include "cdlab/orchestrator/remote.hpp"
#include "cdlab/orchestrator/report.hpp"
#include "cdlab/orchestrator/security_init.hpp"

namespace fs = std::filesystem;
using namespace cdlab;

namespace {

orchestrator::Timeout from_seconds(double s) {
  return std::chrono::ceil<orchestrator::Timeout>(std::chrono::duration<double>(s));
}

std::string seconds_text(orchestrator::Timeout t) {
  std::ostringstream o;
  o << static_cast<double>(t.count()) / 1000.0;
  return o.str();
}

/// --NAME SECONDS (fractions allowed, > 0) into `field`.
void add_timeout(CLI::App& app, const std::string& flag, orchestrator::Timeout& field,
                 const std::string& help) {
  app.add_option_function<double>(
         flag, [&field](double s) { field = from_seconds(s); },
         help + " (seconds, fractions allowed)")
      ->check(CLI::PositiveNumber)
      // Bounded so the conversion to milliseconds cannot overflow (11.5 days).
      ->check(CLI::Range(0.0, 1e6))
      ->type_name("SECONDS")
      ->default_str(seconds_text(field));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cdlab: cross-directional control testbed (Featherstone & Braatz 1997)"};
  app.require_subcommand(1);

  // ---- run
  auto* run = app.add_subcommand("run", "run scenarios end to end over DDS and write reports");
  std::vector<std::string> scenarios;
  std::string out;
  std::optional<std::uint64_t> seed;
  orchestrator::RunOptions ro;
  dds::DdsOptions dds_run;
  run->add_option("scenario", scenarios, "shipped scenario name or TOML path (several allowed)")
      ->required();
  run->add_option("--out", out,
                  "run folder (default runs/<scenario>-seed<N>; with several "
                  "scenarios, one subfolder each)");
  run->add_option("--seed", seed, "seed of every random draw (default: the scenario's run.seed)")
      ->check(dds::UnsignedInteger);
  run->add_flag("--attach", ro.attach,
                "use components already running (other hosts, docker compose) instead of "
                "starting them; they stay up, idle, after the run");
  dds::add_dds_options(*run, dds_run, "orchestrator");
  run->get_option("--domain")->default_str("100 + pid % 100 (own run), 0 with --attach");
  run->add_option("--bin-dir", ro.bin_dir,
                  "where cdlab-plant, cdlab-identifier and cdlab-controller are (default: beside "
                  "cdlab)");
  add_timeout(*run, "--discovery-timeout", ro.discovery_timeout,
              "how long to wait for every component's first Status");
  add_timeout(*run, "--answer-timeout", ro.answer_timeout,
              "how long a Control command may go unanswered (also: the external controllers' "
              "--check-scenario, the children's exit after SHUTDOWN)");
  add_timeout(*run, "--progress-timeout", ro.progress_timeout,
              "how long identification or an arm may go without a new sample (also: the "
              "identifier's model in mode \"given\", the plant's \"finished\" after an arm)");
  add_timeout(*run, "--design-timeout", ro.design_timeout,
              "how long to wait for every controller instance's design after the model");
  add_timeout(*run, "--silence-timeout", ro.silence_timeout,
              "how long the controller in charge may leave the plant's samples unanswered");
  add_timeout(*run, "--heartbeat-timeout", ro.heartbeat_timeout,
              "with --attach: how long a component may send no Status before the run fails");
  run->add_option("--swap-lead", ro.swap_lead,
                  "live swaps take effect this many samples after the request")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();

  // ---- montecarlo
  auto* mc = app.add_subcommand("montecarlo", "N seeds of a scenario with the in-process cores");
  std::string mc_scenario, mc_out;
  experiment::MonteCarloOptions mo;
  mc->add_option("scenario", mc_scenario, "shipped scenario name or TOML path")->required();
  // Bounded: every seed's result is kept until the end, and each job is a thread.
  mc->add_option("--runs", mo.runs, "number of seeds")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  mc->add_option("--jobs", mo.jobs, "worker threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  mc->add_option("--first-seed", mo.first_seed, "seeds first..first+runs-1")
      ->check(dds::UnsignedInteger)
      ->capture_default_str();
  mc->add_option("--out", mc_out, "folder for montecarlo.json (default runs/<scenario>-mc)");
  bool quiet = false;
  mc->add_flag("--quiet", quiet, "no progress bar");

  // ---- swap
  auto* swap = app.add_subcommand("swap", "hand the loop of a running run to another controller");
  std::string to;
  dds::DdsOptions dds_swap;
  swap->add_option("--to", to, "controller instance of the run's scenario ([controllers.NAME])")
      ->required();
  dds::add_dds_options(*swap, dds_swap, "orchestrator");
  std::string swap_arm;
  unsigned long long swap_at = 0;
  swap->add_option("--arm", swap_arm,
                   "arm to swap in (default: the one running; a later arm "
                   "gets the swap when it starts)");
  swap->add_option("--at-sample", swap_at,
                   "sample of the arm at which the swap takes effect "
                   "(default: --swap-lead samples ahead)")
      ->check(dds::UnsignedInteger);
  orchestrator::Timeout swap_timeout{10000};
  add_timeout(*swap, "--timeout", swap_timeout, "how long to wait for the orchestrator's answer");

  // ---- status
  auto* status = app.add_subcommand(
      "status", "show the components on a domain/partition and whether a plant is publishing");
  dds::DdsOptions dds_status;
  dds::add_dds_options(*status, dds_status, "observer");
  orchestrator::Timeout listen_for{2000};
  add_timeout(*status, "--listen", listen_for, "how long to listen");

  // ---- scenarios
  auto* list = app.add_subcommand("scenarios", "list the shipped scenarios");
  auto* check = app.add_subcommand(
      "check", "validate a scenario file (and its controllers' settings) and exit");
  std::string check_path;
  check->add_option("scenario", check_path)->required();
  orchestrator::Timeout check_timeout{30000};
  add_timeout(*check, "--timeout", check_timeout,
              "how long an external controller's --check-scenario may take");

  // ---- security init
  auto* security = app.add_subcommand("security", "DDS Security files (docs/SECURITY.md)");
  security->require_subcommand(1);
  auto* security_init = security->add_subcommand(
      "init", "make a CA, one identity per role, the governance and the permissions in DIR");
  orchestrator::SecurityInitOptions sec;
  security_init->add_option("dir", sec.dir, "folder for the files (must be empty)")->required();
  security_init->add_flag("--force", sec.force, "replace the files of a non-empty DIR");
  security_init->add_option("--days", sec.days, "validity of certificates and permissions")
      ->check(CLI::Range(1, 36500))
      ->capture_default_str();

  CLI11_PARSE(app, argc, argv);

  // Bad network or security settings are bad options: refused before anything starts.
  for (const auto& [sub, d] : {std::pair{run, &dds_run}, {swap, &dds_swap}, {status, &dds_status}})
    try {
      if (*sub) d->network.validate();
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "cdlab %s: %s\n", sub->get_name().c_str(), e.what());
      return 2;
    }

  try {
    if (*list) {
      for (const auto& n : config::shipped_scenarios()) std::cout << n << "\n";
      return 0;
    }
    if (*security_init) {
      orchestrator::security_init(sec);
      std::cout << "DDS Security files written to " << sec.dir << " (keep " << sec.dir
                << "/ca on this machine; docs/SECURITY.md)\n";
      return 0;
    }
    if (*check) {
      const auto s = config::load_scenario(check_path);
      orchestrator::check_controllers(s, check_timeout);
      std::cout << s.origin << ": scenario " << s.name << " is valid\n";
      return 0;
    }
    if (*swap) {
      const auto answer = orchestrator::request_swap(dds_swap, to, swap_arm, swap_at, swap_timeout);
      if (!answer.accepted) {
        std::fprintf(stderr, "cdlab: the orchestrator of run %s refused the swap: %s\n",
                     answer.run_id.c_str(), answer.detail.c_str());
        return 1;
      }
      std::cout << answer.detail << "\n";
      return 0;
    }
    if (*status) {
      const auto snap = orchestrator::listen(dds_status, listen_for);
      for (const auto& c : snap.components)
        std::printf("%-16s %-12s %s\n", c.component.c_str(), c.state.c_str(), c.run_id.c_str());
      std::printf("profiles: %lld, applied inputs: %lld in %s s\n", snap.profiles, snap.applied,
                  seconds_text(listen_for).c_str());
      return 0;
    }
    if (*mc) {
      // The seeds first..first+runs-1 must not wrap around.
      if (mo.first_seed > UINT64_MAX - static_cast<std::uint64_t>(mo.runs - 1)) {
        std::fprintf(stderr, "cdlab montecarlo: --first-seed %llu + --runs %d passes 2^64 - 1\n",
                     static_cast<unsigned long long>(mo.first_seed), mo.runs);
        return 2;
      }
      const auto s = config::load_scenario(mc_scenario);
      mo.progress = !quiet;
      const auto j = experiment::run_montecarlo(s, mo);
      const fs::path dir = mc_out.empty() ? fs::path("runs") / (s.name + "-mc") : fs::path(mc_out);
      fs::create_directories(dir);
      std::ofstream(dir / "montecarlo.json") << j.dump(2) << "\n";
      std::cout << j.dump(2) << "\n"
                << "written to " << (dir / "montecarlo.json").string() << "\n";
      return 0;
    }
    // run: validate every scenario (and its controllers) before starting anything.
    std::vector<config::Scenario> loaded;
    for (const auto& name : scenarios) {
      loaded.push_back(config::load_scenario(name));
      orchestrator::check_controllers(loaded.back(), ro.answer_timeout);
    }
    ro.dds = dds_run;
    if (run->get_option("--domain")->count() == 0)
      ro.dds.domain = ro.attach ? 0 : 100 + static_cast<int>(::getpid() % 100);
    if (run->get_option("--partition")->count() == 0 && !ro.attach)
      ro.dds.partition = "cdlab-" + std::to_string(::getpid());
    if (ro.bin_dir.empty()) ro.bin_dir = orchestrator::executable_dir();
    ro.validate();
    std::string tables;
    for (const auto& s : loaded) {
      ro.seed = seed.value_or(s.run.seed);
      fs::path dir;
      if (out.empty())
        dir = fs::path("runs") / (s.name + "-seed" + std::to_string(ro.seed));
      else
        dir = loaded.size() > 1 ? fs::path(out) / s.name : fs::path(out);
      ro.out_dir = dir.string();
      std::fprintf(stderr, "cdlab: running %s (seed %llu) on DDS domain %d, partition %s\n",
                   s.name.c_str(), static_cast<unsigned long long>(ro.seed), ro.dds.domain,
                   ro.dds.partition.c_str());
      const auto result = orchestrator::run_over_dds(s, ro);
      orchestrator::write_run_folder(ro.out_dir, s, result);
      const std::string table = orchestrator::sigma_table(s, result);
      tables += table + "  run folder: " + ro.out_dir + "\n\n";
    }
    std::cout
        << "\nStandard deviation sigma of the profile (initial disturbance, final per arm)\n\n"
        << tables;
    return 0;
  } catch (const config::ScenarioError& e) {
    std::fprintf(stderr, "cdlab: scenario error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    orchestrator::terminate_all_children();
    std::fprintf(stderr, "cdlab: %s\n", e.what());
    return 1;
  }
}

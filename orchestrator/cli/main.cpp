// cdlab: the user's entry point. Runs the paper's experiments over DDS (starting every
// component itself, or attaching to components running elsewhere), Monte Carlo studies with
// the in-process cores, live controller swaps, and checks of scenarios and of who is up.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dashboard/requests.hpp"
#include "cdlab/dds/cli_options.hpp"
#include "cdlab/experiment/merge.hpp"
#include "cdlab/experiment/montecarlo.hpp"
#include "cdlab/experiment/sweep.hpp"
#include "cdlab/orchestrator/child_process.hpp"
#include "cdlab/orchestrator/components.hpp"
#include "cdlab/orchestrator/dashboard.hpp"
#include "cdlab/orchestrator/dds_run.hpp"
#include "cdlab/orchestrator/remote.hpp"
#include "cdlab/orchestrator/report.hpp"
#include "cdlab/orchestrator/security_init.hpp"
#include "cdlab/orchestrator/sweep_figure.hpp"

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

/// The seed options every study takes (montecarlo, sweep).
void add_study_options(CLI::App& app, experiment::MonteCarloOptions& o, std::string& shard,
                       std::string& out, bool& quiet, const std::string& out_help) {
  // Bounded: every seed's result is kept until the end, and each job is a thread.
  app.add_option("--runs", o.runs, "number of seeds")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--jobs", o.jobs, "worker threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--first-seed", o.first_seed, "seeds first..first+runs-1")
      ->check(dds::UnsignedInteger)
      ->capture_default_str();
  app.add_option("--shard", shard,
                 "run only shard K of N (1-based; contiguous blocks of the seeds) and write a "
                 "shard file for `cdlab merge` (docs/STUDIES.md)")
      ->type_name("K/N");
  app.add_option("--out", out, out_help);
  app.add_flag("--quiet", quiet, "no progress bar");
}

/// Exactly the bytes `cdlab merge` writes for the same study.
void write_json(const fs::path& p, const nlohmann::json& j) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

std::string shard_file_name(const std::string& kind, const experiment::Shard& sh) {
  return kind + "-shard-" + std::to_string(sh.index) + "-of-" + std::to_string(sh.count) + ".json";
}

std::string median_text(const nlohmann::json& v) {
  if (!v.is_number()) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v.get<double>());
  return buf;
}

/// The medians of sweep.json as a table on stdout: one row per combination, per arm
/// "median [q25, q75]" of sigma_final and the settled share when not all settled.
void print_sweep(const nlohmann::json& sw) {
  std::printf("%s: sigma_final median [q25, q75] over %lld seeds (%s)\n",
              sw["scenario"].get<std::string>().c_str(), sw["runs"].get<long long>(),
              sw["seeds"].get<std::string>().c_str());
  for (const auto& p : sw["points"]) {
    std::string label;
    for (const auto& [k, v] : p["values"].items())
      label += (label.empty() ? "" : ", ") + k + "=" + v.dump();
    std::printf("  %s\n", label.c_str());
    for (const auto& a : p["arms"]) {
      std::printf("    %-14s %s [%s, %s]", a["name"].get<std::string>().c_str(),
                  median_text(a["sigma_final_median"]).c_str(),
                  median_text(a["sigma_final_q25"]).c_str(),
                  median_text(a["sigma_final_q75"]).c_str());
      const double settled = a["settled_share"].get<double>();
      if (settled < 1.0) std::printf("  settled in %.0f%%", 100 * settled);
      std::printf("\n");
    }
  }
}

void write_sweep(const fs::path& dir, const nlohmann::json& sw) {
  fs::create_directories(dir);
  write_json(dir / "sweep.json", sw);
  print_sweep(sw);
  const auto figs = orchestrator::write_sweep_figures(dir.string(), sw);
  std::string names;
  for (const auto& f : figs.svg) names += " " + f;
  std::cout << "written to " << (dir / "sweep.json").string()
            << (figs.drawn ? " and" : "; data for") << names << "\n";
}

void write_montecarlo(const fs::path& dir, const nlohmann::json& j) {
  fs::create_directories(dir);
  write_json(dir / "montecarlo.json", j);
  std::cout << j.dump(2) << "\n"
            << "written to " << (dir / "montecarlo.json").string() << "\n";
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
  run->add_option_function<int>(
         "--wait-readers", [&ro](int n) { ro.wait_readers = n; },
         "start gate: before the first phase, wait until N readers outside the run's own "
         "components (observers, another DDS implementation) matched Profile and AppliedInput "
         "(default: the scenario's run.wait_readers, 0 = no gate)")
      ->check(CLI::Range(0, static_cast<int>(config::limits::kMaxWaitReaders)))
      ->type_name("N");
  run->add_option_function<double>(
         "--wait-readers-timeout", [&ro](double s) { ro.wait_readers_timeout = from_seconds(s); },
         "how long the start gate waits before the run fails (seconds, fractions allowed; "
         "default: the scenario's run.wait_readers_timeout, 30)")
      ->check(CLI::PositiveNumber)
      ->check(CLI::Range(0.0, 1e6))
      ->type_name("SECONDS");
  std::string run_dashboard_at;
  run->add_option("--dashboard", run_dashboard_at,
                  "also start `cdlab dashboard` on the run's domain and partition, listening on "
                  "ADDR (default 127.0.0.1:8080; write --dashboard=ADDR before the scenario); it "
                  "prints the page's URL")
      ->expected(0, 1)
      ->type_name("[ADDR]");
  run->add_option("--swap-lead", ro.swap_lead,
                  "live swaps take effect this many samples after the request")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();

  // ---- montecarlo
  auto* mc = app.add_subcommand("montecarlo", "N seeds of a scenario with the in-process cores");
  std::string mc_scenario, mc_out;
  experiment::MonteCarloOptions mo;
  mc->add_option("scenario", mc_scenario, "shipped scenario name or TOML path")->required();
  std::string mc_shard;
  bool quiet = false;
  add_study_options(*mc, mo, mc_shard, mc_out, quiet,
                    "folder for montecarlo.json or the shard file (default runs/<scenario>-mc)");

  // ---- sweep
  auto* sweep = app.add_subcommand(
      "sweep", "a Monte Carlo study at every value of numeric scenario settings (docs/STUDIES.md)");
  std::string sw_scenario, sw_out, sw_shard;
  std::vector<std::string> sw_sets;
  experiment::MonteCarloOptions so;
  bool sw_quiet = false;
  sweep->add_option("scenario", sw_scenario, "shipped scenario name or TOML path")->required();
  sweep
      ->add_option("--set", sw_sets,
                   "KEY=V1,V2,...: the scenario's TOML key (controllers.qpf.alpha, "
                   "plant.noise_variance, identification.tests, constraint_sets.CS-1.u_max, "
                   "run.max_duration) and its values; several --set: every combination")
      ->required()
      ->expected(1)
      ->take_all()
      ->type_name("KEY=V1,V2,...");
  so.runs = 20;
  add_study_options(*sweep, so, sw_shard, sw_out, sw_quiet,
                    "folder for sweep.json and sweep.svg, or the shard file (default "
                    "runs/<scenario>-sweep)");

  // ---- merge
  auto* merge = app.add_subcommand(
      "merge", "combine the shard files of one study into the JSON an unsharded run writes");
  std::vector<std::string> merge_files;
  std::string merge_out;
  merge->add_option("shards", merge_files, "every shard file of the study (any order)")->required();
  merge->add_option("--out", merge_out,
                    "folder for montecarlo.json or sweep.json and its figures (default "
                    "runs/<scenario>-mc or runs/<scenario>-sweep)");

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

  // ---- pause, resume
  auto* pause = app.add_subcommand(
      "pause", "hold the running arm of a lockstep run before a sample (until `cdlab resume`)");
  dds::DdsOptions dds_pause;
  dds::add_dds_options(*pause, dds_pause, "orchestrator");
  unsigned long long pause_at = 0;
  pause
      ->add_option("--at-sample", pause_at,
                   "the plant stops before this sample of the running arm (default: --swap-lead "
                   "samples ahead)")
      ->check(dds::UnsignedInteger);
  orchestrator::Timeout pause_timeout{10000};
  add_timeout(*pause, "--timeout", pause_timeout, "how long to wait for the orchestrator's answer");
  auto* resume = app.add_subcommand("resume", "let the arm paused by `cdlab pause` go on");
  dds::DdsOptions dds_resume;
  dds::add_dds_options(*resume, dds_resume, "orchestrator");
  orchestrator::Timeout resume_timeout{10000};
  add_timeout(*resume, "--timeout", resume_timeout,
              "how long to wait for the orchestrator's answer");

  // ---- status
  auto* status = app.add_subcommand(
      "status", "show the components on a domain/partition and whether a plant is publishing");
  dds::DdsOptions dds_status;
  dds::add_dds_options(*status, dds_status, "observer");
  orchestrator::Timeout listen_for{2000};
  add_timeout(*status, "--listen", listen_for, "how long to listen");

  // ---- dashboard
  auto* dash = app.add_subcommand(
      "dashboard",
      "a live page of a running run in a browser: profile, actuators and their limits, the "
      "time x position map, sigma, designs, events; swaps (docs/DESIGN.md \"Dashboard\")");
  orchestrator::DashboardOptions dash_o;
  dds::add_dds_options(*dash, dash_o.dds, "orchestrator");
  dash->add_option("--listen", dash_o.listen,
                   "HOST:PORT of the page (port 0: any free one; the URL is printed). Loopback "
                   "by default; any other address requires the token printed at start, which "
                   "the page then presents (the printed URL carries it)")
      ->capture_default_str();
  dash->add_flag("--require-token", dash_o.require_token,
                 "require the token on loopback too (other users of this machine can reach a "
                 "loopback port)");
  dash->add_option("--scenario", dash_o.scenario,
                   "the run's scenario (name or file): instances, arms and limits for a page that "
                   "joins mid-run (otherwise they come with the next RESET)");
  dash->add_option("--web-dir", dash_o.web_dir,
                   "the page's files (default: share/cdlab/dashboard beside the executable)");
  dash->add_option("--chartjs", dash_o.chartjs, "Chart.js (Debian package libjs-chart.js)")
      ->capture_default_str();
  dash->add_option("--period", dash_o.period_ms,
                   "milliseconds between live updates (10..100: at least 10 per second)")
      ->capture_default_str();
  dash->add_option("--max-clients", dash_o.max_clients, "pages at once (1..32)")
      ->capture_default_str();
  add_timeout(*dash, "--swap-timeout", dash_o.swap_timeout,
              "how long a swap from the page waits for the orchestrator's answer");
  int dash_parent = 0;
  dash->add_option("--parent-pid", dash_parent,
                   "stop when process P ends (`cdlab run --dashboard` passes its own pid)")
      ->type_name("P");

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
  for (const auto& [sub, d] : {std::pair{run, &dds_run},
                               {swap, &dds_swap},
                               {pause, &dds_pause},
                               {resume, &dds_resume},
                               {status, &dds_status},
                               {dash, &dash_o.dds}})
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
    if (*pause || *resume) {
      const auto answer = *pause ? orchestrator::request_pause(dds_pause, pause_at, pause_timeout)
                                 : orchestrator::request_resume(dds_resume, resume_timeout);
      if (!answer.accepted) {
        std::fprintf(stderr, "cdlab: the orchestrator of run %s refused to %s: %s\n",
                     answer.run_id.c_str(), *pause ? "pause" : "resume", answer.detail.c_str());
        return 1;
      }
      std::cout << answer.detail << "\n";
      return 0;
    }
    if (*dash) {
      try {
        dash_o.validate();
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "cdlab dashboard: %s\n", e.what());
        return 2;
      }
      dds::exit_with_parent(static_cast<pid_t>(dash_parent));
      return orchestrator::run_dashboard(dash_o);
    }
    if (*status) {
      const auto snap = orchestrator::listen(dds_status, listen_for);
      for (const auto& c : snap.components)
        std::printf("%-16s %-12s %s\n", c.component.c_str(), c.state.c_str(), c.run_id.c_str());
      std::printf("profiles: %lld, applied inputs: %lld in %s s\n", snap.profiles, snap.applied,
                  seconds_text(listen_for).c_str());
      return 0;
    }
    if (*mc || *sweep) {
      const bool is_mc = mc->parsed();
      experiment::MonteCarloOptions& o = is_mc ? mo : so;
      const std::string& shard = is_mc ? mc_shard : sw_shard;
      const char* sub = is_mc ? "montecarlo" : "sweep";
      o.progress = !(is_mc ? quiet : sw_quiet);
      const auto s = config::load_scenario(is_mc ? mc_scenario : sw_scenario);
      std::optional<experiment::Sweep> study;
      try {
        if (!shard.empty()) o.shard = experiment::parse_shard(shard);
        o.validate();
        if (!is_mc) {
          std::vector<experiment::SweepSetting> sets;
          for (const auto& a : sw_sets) sets.push_back(experiment::parse_set(a));
          study.emplace(s, std::move(sets));
        }
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "cdlab %s: %s\n", sub, e.what());
        return 2;
      }
      const std::string& out_opt = is_mc ? mc_out : sw_out;
      const fs::path dir = out_opt.empty()
                               ? fs::path("runs") / (s.name + (is_mc ? "-mc" : "-sweep"))
                               : fs::path(out_opt);
      if (o.shard.sharded()) {
        const auto j =
            is_mc ? experiment::run_montecarlo_shard(s, o) : experiment::run_sweep_shard(*study, o);
        fs::create_directories(dir);
        const fs::path file = dir / shard_file_name(sub, o.shard);
        write_json(file, j);
        const auto [begin, end] = experiment::shard_range(o.runs, o.shard);
        std::cout << "shard " << o.shard.index << "/" << o.shard.count << " (seeds "
                  << o.first_seed + static_cast<std::uint64_t>(begin) << ".."
                  << o.first_seed + static_cast<std::uint64_t>(end) - 1 << ") written to "
                  << file.string() << "; combine all " << o.shard.count << " with cdlab merge\n";
        return 0;
      }
      if (is_mc)
        write_montecarlo(dir, experiment::run_montecarlo(s, o));
      else
        write_sweep(dir, experiment::run_sweep(*study, o));
      return 0;
    }
    if (*merge) {
      experiment::MergedStudy m;
      try {
        m = experiment::merge_shard_files(merge_files);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "cdlab merge: %s\n", e.what());
        return 2;
      }
      const bool is_mc = m.kind == "montecarlo";
      const fs::path dir = merge_out.empty()
                               ? fs::path("runs") / (m.scenario + (is_mc ? "-mc" : "-sweep"))
                               : fs::path(merge_out);
      if (is_mc)
        write_montecarlo(dir, m.document);
      else
        write_sweep(dir, m.document);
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
    // --dashboard: the page of this run, started as a child (its URL line goes to our stdout;
    // it is stopped with us, or by its parent-death signal if we are killed).
    std::unique_ptr<orchestrator::ChildProcess> dashboard_child;
    if (run->get_option("--dashboard")->count() > 0) {
      const std::string at = run_dashboard_at.empty() ? "127.0.0.1:8080" : run_dashboard_at;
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
      const auto net = orchestrator::dds_arguments(ro.dds);
      args.insert(args.end(), net.begin(), net.end());
      if (loaded.size() == 1) args.insert(args.end(), {"--scenario", scenarios.front()});
      dashboard_child = std::make_unique<orchestrator::ChildProcess>("cdlab dashboard", args);
    }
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
        << "\nStandard deviation sigma and 2-sigma of the profile (initial disturbance, final per "
           "arm)\n\n"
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

#include "study.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <stdexcept>

#include "cdlab/dds/cli_options.hpp"
#include "cdlab/report/sweep_figure.hpp"

namespace cdlab::cli {
namespace fs = std::filesystem;

namespace {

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

}  // namespace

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

int run_study(const Study& study, const config::Scenario& s, experiment::MonteCarloOptions& o,
              const std::string& shard, const std::string& out) {
  try {
    if (!shard.empty()) o.shard = experiment::parse_shard(shard);
    o.validate();
    if (study.prepare) study.prepare();
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "cdlab %s: %s\n", study.kind.c_str(), e.what());
    return 2;
  }
  const fs::path dir =
      out.empty() ? fs::path("runs") / (s.name + study.folder_suffix) : fs::path(out);
  if (o.shard.sharded()) {
    const auto j = study.run_shard();
    fs::create_directories(dir);
    const fs::path file = dir / shard_file_name(study.kind, o.shard);
    write_json(file, j);
    const auto [begin, end] = experiment::shard_range(o.runs, o.shard);
    std::cout << "shard " << o.shard.index << "/" << o.shard.count << " (seeds "
              << o.first_seed + static_cast<std::uint64_t>(begin) << ".."
              << o.first_seed + static_cast<std::uint64_t>(end) - 1 << ") written to "
              << file.string() << "; combine all " << o.shard.count << " with cdlab merge\n";
    return 0;
  }
  study.run_all(dir);
  return 0;
}

void write_montecarlo(const fs::path& dir, const nlohmann::json& j) {
  fs::create_directories(dir);
  write_json(dir / "montecarlo.json", j);
  std::cout << j.dump(2) << "\n"
            << "written to " << (dir / "montecarlo.json").string() << "\n";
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

}  // namespace cdlab::cli

// `cdlab merge`: the shard files of one study combined into the JSON an unsharded run writes.

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "cdlab/experiment/merge.hpp"
#include "study.hpp"
#include "subcommand.hpp"

namespace cdlab::cli {
namespace {

namespace fs = std::filesystem;

class MergeCommand : public Subcommand {
 public:
  explicit MergeCommand(CLI::App& app)
      : Subcommand(app.add_subcommand(
            "merge",
            "combine the shard files of one study into the JSON an unsharded run writes")) {
    app_->add_option("shards", files_, "every shard file of the study (any order)")->required();
    app_->add_option("--out", out_,
                     "folder for montecarlo.json or sweep.json and its figures (default "
                     "runs/<scenario>-mc or runs/<scenario>-sweep)");
  }

  int run() override {
    experiment::MergedStudy m;
    try {
      m = experiment::merge_shard_files(files_);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "cdlab merge: %s\n", e.what());
      return 2;
    }
    const bool is_mc = m.kind == "montecarlo";
    const fs::path dir = out_.empty() ? fs::path("runs") / (m.scenario + (is_mc ? "-mc" : "-sweep"))
                                      : fs::path(out_);
    if (is_mc)
      write_montecarlo(dir, m.document);
    else
      write_sweep(dir, m.document);
    return 0;
  }

 private:
  std::vector<std::string> files_;
  std::string out_;
};

}  // namespace

std::unique_ptr<Subcommand> add_merge(CLI::App& app) { return std::make_unique<MergeCommand>(app); }

}  // namespace cdlab::cli

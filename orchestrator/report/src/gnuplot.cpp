#include "cdlab/report/gnuplot.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cdlab/process/child_process.hpp"

namespace cdlab::orchestrator {
namespace fs = std::filesystem;

namespace {

/// gnuplot's path on PATH, or empty (looked up here: no shell runs anywhere in cdlab).
std::string find_gnuplot() {
  const char* path = std::getenv("PATH");
  const std::string dirs = path != nullptr ? path : "/usr/bin:/bin";
  for (std::size_t start = 0; start <= dirs.size();) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const fs::path p = fs::path(start == end ? "." : dirs.substr(start, end - start)) / "gnuplot";
    if (::access(p.c_str(), X_OK) == 0 && fs::is_regular_file(p)) return p.string();
    start = end + 1;
  }
  return {};
}

}  // namespace

std::string gnuplot_string(const std::string& text) {
  // In a single-quoted gnuplot string only '' is special (one quote); a line break would end
  // the command, so control characters become spaces. Names are validated to a safe set
  // (config), and this holds whatever reaches a script.
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'') {
      out += "''";
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

bool draw_gnuplot(const std::string& dir, const std::vector<std::string>& scripts,
                  const std::string& what) {
  const std::string gnuplot = find_gnuplot();
  if (gnuplot.empty()) {
    std::fprintf(stderr, "cdlab: gnuplot not found; the %s's .dat and .gp files are in %s\n",
                 what.c_str(), dir.c_str());
    return false;
  }
  bool ok = true;
  for (const auto& script : scripts) {
    ChildProcess plot("gnuplot", {gnuplot, script}, (fs::path(dir) / "gnuplot.log").string(), dir);
    const auto rc = plot.wait(std::chrono::seconds(60));
    if (!rc || *rc != 0) ok = false;
  }
  if (!ok)
    std::fprintf(stderr, "cdlab: gnuplot reported errors, see %s/gnuplot.log\n", dir.c_str());
  return ok;
}

}  // namespace cdlab::orchestrator

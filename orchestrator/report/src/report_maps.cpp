// Time x position maps of each arm (the standard CD display): the noise-free profile and the
// applied actuators as heat maps, position across, time up, from the kept series.

#include <algorithm>
#include <cmath>
#include <sstream>

#include "cdlab/core/text_format.hpp"
#include "cdlab/report/gnuplot.hpp"
#include "report_parts.hpp"

namespace cdlab::orchestrator::report_detail {
using core::general;
namespace fs = std::filesystem;

namespace {

/// The palette range of a panel: symmetric around 0 so white is zero (a tiny floor keeps
/// gnuplot's range valid for an all-zero panel).
std::string symmetric_range(double m) {
  const double r = m > 0.0 && std::isfinite(m) ? m : 1e-12;
  // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on "[" + temporary.
  std::string out = "[";
  out += general(-r, 6);
  out += ':';
  out += general(r, 6);
  out += ']';
  return out;
}

}  // namespace

void write_map_figure(const fs::path& figs, const config::Scenario& s,
                      const experiment::ArmRecorder& rec) {
  const auto& t = rec.times();
  if (t.empty()) return;
  const std::string name = rec.metrics().name;
  const long times = static_cast<long>(t.size());
  const long n = static_cast<long>(rec.outputs().front().size());
  const long t_stride = (times + kMapMaxTimes - 1) / kMapMaxTimes;
  const long p_stride = std::max<long>(1, (n + kMapMaxPositions - 1) / kMapMaxPositions);
  double max_y = 0.0, max_u = 0.0;
  std::ostringstream d;
  d << "# time position y u (every " << t_stride << ". kept sample, every " << p_stride
    << ". position; a blank line between times)\n";
  for (long k = 0; k < times; k += t_stride) {
    const Eigen::VectorXd& y = rec.outputs()[static_cast<std::size_t>(k)];
    const Eigen::VectorXd& u = rec.inputs()[static_cast<std::size_t>(k)];
    for (long i = 0; i < n; i += p_stride) {
      const double yi = i < y.size() ? y(i) : NAN;
      const double ui = i < u.size() ? u(i) : NAN;
      if (std::isfinite(yi)) max_y = std::max(max_y, std::abs(yi));
      if (std::isfinite(ui)) max_u = std::max(max_u, std::abs(ui));
      d << t[static_cast<std::size_t>(k)] << " " << i + 1 << " " << yi << " " << ui << "\n";
    }
    d << "\n";
  }
  const std::string stem = "map_" + name;
  write_file(figs / (stem + ".dat"), d.str());
  const std::string data = gnuplot_string(stem + ".dat");
  std::string marks;
  for (const auto& e : rec.events())
    if (e.kind == "swap" || e.kind == "failover")
      marks += "set arrow from graph 0, first " + general(e.t, 10) + " to graph 1, first " +
               general(e.t, 10) + " nohead dt 2 lw 1.5 lc rgb 'black' front\n";
  std::string gp =
      "# Time x position maps (the standard CD display): the noise-free profile (left) and the\n"
      "# applied actuators (right), position across, time up; white is 0. Dashed lines: swaps\n"
      "# and failovers.\n"
      "set terminal svg size 1100,520 dynamic background rgb 'white'\n"
      "set termoption noenhanced\n"
      "set output " +
      gnuplot_string(stem + ".svg") +
      "\n"
      "set multiplot layout 1,2 title " +
      gnuplot_string(s.name + ", " + name + ": time x position") +
      "\n"
      "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\n"
      "set xlabel 'position (measurement point / actuator)'\nset ylabel 'time'\n"
      "set xrange [0.5:" +
      std::to_string(n) + ".5]\nset yrange [" + general(t.front(), 10) + ":" +
      general(t.back(), 10) + "]\n" + marks + "set title 'profile y (noise free)'\nset cbrange " +
      symmetric_range(max_y) + "\nplot " + data +
      " using 2:1:3 with image notitle\n"
      "set title 'applied actuators u'\nset cbrange " +
      symmetric_range(max_u) + "\nplot " + data +
      " using 2:1:4 with image notitle\n"
      "unset multiplot\n";
  write_file(figs / (stem + ".gp"), gp);
}

std::string maps_markdown(const experiment::ExperimentResult& r) {
  std::ostringstream md;
  bool any = false;
  for (const auto& rec : r.records) any = any || !rec.times().empty();
  if (!any) return {};
  md << "## Time x position maps\n\n"
     << "Each arm's noise-free profile and applied actuators over time (position across, "
        "time up, white = 0; dashed: swaps and failovers).\n\n";
  for (const auto& rec : r.records)
    if (!rec.times().empty())
      md << "![map " << rec.metrics().name << "](figures/map_" << rec.metrics().name << ".svg)\n\n";
  return md.str();
}

}  // namespace cdlab::orchestrator::report_detail

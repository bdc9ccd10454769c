#include "cdlab/report/sweep_figure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "cdlab/report/gnuplot.hpp"
#include "report_parts.hpp"

namespace cdlab::orchestrator {
namespace fs = std::filesystem;
using nlohmann::json;
using report_detail::write_file;

namespace {

// Not core::format_number: this writes the figure's data (12 significant digits, "NaN" for
// gnuplot), whose bytes must not change; messages use format_number.
std::string num(const json& v) {
  if (!v.is_number()) return "NaN";
  const double x = v.get<double>();
  if (!std::isfinite(x)) return "NaN";
  std::ostringstream o;
  o.precision(12);
  o << x;
  return o.str();
}

std::string value_text(const json& v) {
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  return num(v);
}

}  // namespace

SweepFigures write_sweep_figures(const std::string& dir_name, const json& sw) {
  const fs::path dir(dir_name);
  const json& settings = sw.at("settings");
  const json& points = sw.at("points");
  const json& xs = settings.at(0).at("values");
  const std::size_t n0 = xs.size();
  const std::size_t families = points.size() / n0;
  const std::string key0 = settings.at(0).at("key").get<std::string>();
  const json& arms0 = points.at(0).at("arms");

  // Increasing x, whatever order the values were given in.
  std::vector<std::size_t> order(n0);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return xs[a].get<double>() < xs[b].get<double>();
  });
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& x : xs) {
    lo = std::min(lo, x.get<double>());
    hi = std::max(hi, x.get<double>());
  }
  // A logarithmic axis when the values are positive and span a decade or more (alpha
  // 0.02..0.2, noise variances).
  const bool log_x = lo > 0 && hi / lo >= 10;

  // A logarithmic sigma axis when the bands span more than a factor 20 (a diverging arm
  // next to settled ones), else the settled arms would be a flat line at the bottom.
  double ylo = INFINITY, yhi = -INFINITY;
  for (const auto& p : points)
    for (const auto& a : p.at("arms"))
      for (const char* k : {"sigma_final_q25", "sigma_final_q75"})
        if (a.at(k).is_number() && std::isfinite(a.at(k).get<double>())) {
          ylo = std::min(ylo, a.at(k).get<double>());
          yhi = std::max(yhi, a.at(k).get<double>());
        }
  const bool log_y = ylo > 0 && yhi / ylo > 20;

  SweepFigures out;
  for (std::size_t f = 0; f < families; ++f) {
    const std::string stem = families == 1 ? "sweep" : "sweep-" + std::to_string(f + 1);
    std::ostringstream d;
    d << "# " << key0;
    for (const auto& a : arms0) {
      const std::string n = a.at("name").get<std::string>();
      d << " " << n << ":median " << n << ":q25 " << n << ":q75";
    }
    d << "\n";
    // The first key varies slowest: point (i0, f) is i0 * families + f.
    for (const std::size_t i0 : order) {
      const json& p = points.at(i0 * families + f);
      d << value_text(xs[i0]);
      for (const auto& a : p.at("arms"))
        d << " " << num(a.at("sigma_final_median")) << " " << num(a.at("sigma_final_q25")) << " "
          << num(a.at("sigma_final_q75"));
      d << "\n";
    }
    write_file(dir / (stem + ".dat"), d.str());

    std::string fixed;
    const json& values = points.at(f).at("values");
    for (std::size_t k = 1; k < settings.size(); ++k) {
      const std::string key = settings[k].at("key").get<std::string>();
      fixed += (fixed.empty() ? "" : ", ") + key + " = " + value_text(values.at(key));
    }
    std::string gp =
        "# cdlab sweep: sigma_final median against " + key0 +
        ", interquartile band, one line per arm.\n"
        "set terminal svg size 900,600 dynamic background rgb 'white'\n"
        "set termoption noenhanced\n"
        "set output " +
        gnuplot_string(stem + ".svg") + "\nset title " +
        gnuplot_string(sw.at("scenario").get<std::string>() + ": sigma_final over " +
                       std::to_string(sw.at("runs").get<long long>()) + " seeds (" +
                       sw.at("seeds").get<std::string>() + "), median and quartiles" +
                       (fixed.empty() ? std::string() : "; " + fixed)) +
        "\nset xlabel " + gnuplot_string(key0) +
        "\nset ylabel 'sigma_final'\nset grid\nset key outside right top\n" +
        (log_x ? "set logscale x 10\nset xrange [" + num(lo / 1.2) + ":" + num(hi * 1.2) + "]\n"
               : "set offsets graph 0.05, graph 0.05, 0, 0\n") +
        (log_y ? "set logscale y 10\n" : "") +
        "set style fill transparent solid 0.2 noborder\n"
        "set xtics (";
    for (std::size_t i = 0; i < n0; ++i)
      gp += (i ? ", " : "") + gnuplot_string(value_text(xs[order[i]])) + " " + num(xs[order[i]]);
    gp += ")\nplot ";
    const std::string data = gnuplot_string(stem + ".dat");
    for (std::size_t a = 0; a < arms0.size(); ++a) {
      const std::size_t col = 2 + 3 * a;
      // Own colour, point and dash per arm: arms with equal medians stay visible.
      static const int points_types[] = {7, 5, 9, 11, 13, 15};
      const std::string lc = " lc " + std::to_string(a + 1);
      const std::string style =
          " pt " + std::to_string(points_types[a % 6]) + " dt " + std::to_string(a % 5 + 1);
      gp += std::string(a ? ", \\\n     " : "") + data + " using 1:" + std::to_string(col + 1) +
            ":" + std::to_string(col + 2) + " with filledcurves" + lc + " notitle, \\\n     " +
            data + " using 1:" + std::to_string(col) + " with linespoints lw 2" + style + lc +
            " title " + gnuplot_string(arms0[a].at("name").get<std::string>());
    }
    write_file(dir / (stem + ".gp"), gp + "\n");
    out.svg.push_back(stem + ".svg");
  }

  std::vector<std::string> scripts;
  for (const auto& svg : out.svg)
    scripts.push_back(fs::path(svg).replace_extension(".gp").string());
  out.drawn = draw_gnuplot(dir.string(), scripts, "sweep");
  return out;
}

}  // namespace cdlab::orchestrator

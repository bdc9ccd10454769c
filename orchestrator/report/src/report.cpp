#include "cdlab/report/run_folder.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "cdlab/core/text_format.hpp"
#include "cdlab/experiment/verdict.hpp"
#include "cdlab/record/json_codecs.hpp"
#include "cdlab/report/gnuplot.hpp"
#include "report_parts.hpp"

namespace cdlab::orchestrator {
using core::fixed;
using core::general;
namespace fs = std::filesystem;
using nlohmann::json;

using report_detail::table_cell;
using report_detail::write_file;

namespace {

/// The sigma table's row label of an arm.
std::string arm_label(const experiment::ArmMetrics& a) {
  return a.name + " (" + a.controller + " at " + a.constraint_set +
         (a.model == "true" ? ", true model" : "") + ")";
}

json vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

std::string paper_sigma(const config::Scenario& s, const std::string& key) {
  const auto it = s.paper.sigma.find(key);
  return it == s.paper.sigma.end() ? "—" : fixed(it->second);
}

}  // namespace

namespace {

json summary_with(const config::Scenario& s, const experiment::ExperimentResult& r,
                  const std::vector<report_detail::ArmSpectrum>& spectra) {
  json j;
  j["scenario"] = s.name;
  j["seed"] = r.seed;
  json id = model_json(r.model);
  id["true_gains"] = vec(r.true_gains);
  id["mode"] = s.identification.mode;
  j["identification"] = id;
  json designs = json::object();
  for (const auto& [instance, report] : r.designs) designs[instance] = design_facts_json(report);
  j["designs"] = designs;
  json arms = json::array();
  for (const auto& a : r.arms) {
    const auto limits = report_detail::limit_use(s, a);
    json arm = {{"name", a.name},
                {"controller", a.controller},
                {"constraint_set", a.constraint_set},
                {"model", a.model},
                {"sigma_initial", a.sigma_initial},
                {"sigma_final", a.sigma_final},
                {"two_sigma_initial", a.two_sigma_initial},
                {"two_sigma_final", a.two_sigma_final},
                {"settled", a.settled},
                {"duration", a.duration},
                {"sigma_window_min", a.sigma_window_min},
                {"sigma_window_max", a.sigma_window_max},
                {"max_abs_u", a.max_abs_u},
                {"max_bending", a.max_bending},
                {"constraint_violations", a.constraint_violations},
                {"limit_use",
                 {{"u", limits.u},
                  {"bending", limits.bending},
                  {"near_u", limits.near_u},
                  {"near_bending", limits.near_bending}}}};
    for (const auto& sp : spectra)
      if (sp.arm == a.name) arm["spectrum"] = report_detail::spectrum_json(sp);
    arms.push_back(std::move(arm));
  }
  report_detail::add_diagnosis(arms, s, r);  // per-direction closed-loop diagnosis
  j["arms"] = arms;
  // Only when there is something to say, so a run that worked writes the same bytes as before.
  json failed = json::array();
  for (const auto& f : experiment::failed_arms(r))
    failed.push_back({{"arm", f.arm}, {"why", f.why}});
  if (!failed.empty()) j["failed_arms"] = failed;
  json refused = json::array();
  for (const auto& line : experiment::refused_commands(r)) refused.push_back(line);
  if (!refused.empty()) j["refused_commands"] = refused;
  return j;
}

}  // namespace

std::string sigma_table(const config::Scenario& s, const experiment::ExperimentResult& r) {
  std::ostringstream o;
  o << s.name << " (seed " << r.seed << ")\n";
  std::size_t width = std::string("initial disturbance").size();
  for (const auto& a : r.arms) width = std::max(width, arm_label(a).size());
  const int w = static_cast<int>(width);
  // Columns: sigma and 2-sigma of ours, then the paper's sigma and its double.
  const auto paper2 = [&](const std::string& key) {
    const auto it = s.paper.sigma.find(key);
    return it == s.paper.sigma.end() ? std::string("—") : fixed(2.0 * it->second);
  };
  const auto cell = [](const std::string& text) {
    std::ostringstream c;
    c << std::left << std::setw(8) << text;
    return c.str();
  };
  o << "  " << std::string(width, ' ') << "  " << cell("sigma") << "  " << cell("2-sigma") << "  "
    << cell("paper") << "  " << cell("paper 2s") << "\n";
  if (!r.arms.empty()) {
    const auto& a0 = r.arms.front();
    o << "  " << std::left << std::setw(w) << "initial disturbance"
      << "  " << cell(fixed(a0.sigma_initial)) << "  " << cell(fixed(a0.two_sigma_initial)) << "  "
      << cell(paper_sigma(s, "initial")) << "  " << paper2("initial") << "\n";
  }
  for (const auto& a : r.arms) {
    o << "  " << std::left << std::setw(w) << arm_label(a) << "  " << cell(fixed(a.sigma_final))
      << "  " << cell(fixed(a.two_sigma_final)) << "  " << cell(paper_sigma(s, a.name)) << "  "
      << cell(paper2(a.name));
    if (!a.settled)
      o << "  UNSETTLED after " << fixed(a.duration, 1) << ": sigma " << fixed(a.sigma_window_min)
        << ".." << fixed(a.sigma_window_max) << " over the last window";
    if (!experiment::closed_loop(a)) o << "  OPEN LOOP (no applied input was a command)";
    o << "\n";
  }
  for (const auto& f : experiment::failed_arms(r))
    o << "  FAILED: arm " << f.arm << " " << f.why << "\n";
  for (const auto& line : experiment::refused_commands(r)) o << "  refused: " << line << "\n";
  return o.str();
}

bool write_run_folder(const std::string& dir_name, const config::Scenario& s,
                      const experiment::ExperimentResult& r) {
  const fs::path dir(dir_name);
  const fs::path figs = dir / "figures";
  fs::create_directories(figs);
  // The spectra feed summary.json, their figures and report.md: computed once.
  const auto spectra = report_detail::arm_spectra(s, r);
  write_file(dir / "summary.json", summary_with(s, r, spectra).dump(2) + "\n");

  // ---- figure 6 / 12: gains with 95% intervals and true values
  {
    std::ostringstream d;
    d << "# index spatial_frequency model_gain ci_radius true_gain\n";
    for (Eigen::Index i = 0; i < r.model.gains.size(); ++i)
      d << i + 1 << " " << i << " " << r.model.gains(i) << " " << r.model.gain_radius(i) << " "
        << (i < r.true_gains.size() ? r.true_gains(i) : NAN) << "\n";
    write_file(figs / "gains.dat", d.str());
    write_file(
        figs / "gains.gp",
        "# Paper Figures 6/12: model gains with 95% confidence intervals, true gains (*).\n"
        "set terminal svg size 800,500 dynamic background rgb 'white'\n"
        "set termoption noenhanced\n"
        "set output 'gains.svg'\n"
        "set title " +
            gnuplot_string(s.name + ": identified gains, 95% intervals, true gains") +
            "\n"
            "set xlabel 'distinct gain (by spatial frequency)'\nset ylabel 'gain'\n"
            "set logscale y 10\nset yrange [1e-3:*]\n"
            "set key top right\nset grid\n"
            "set style fill transparent solid 0.3\n"
            "plot 'gains.dat' using 1:(abs($3)):(abs($3)-$4 > 1e-3 ? abs($3)-$4 : "
            "1e-3):(abs($3)+$4) "
            "with yerrorbars title '|model gain| with 95% interval', \\\n"
            "     'gains.dat' using 1:(abs($5)) with points pt 3 ps 1.5 title '|true gain| (*)'\n");
    // A signed, linear-axis version: shows which intervals contain zero.
    write_file(
        figs / "gains_signed.gp",
        "set terminal svg size 800,500 dynamic background rgb 'white'\n"
        "set termoption noenhanced\n"
        "set output 'gains_signed.svg'\n"
        "set title " +
            gnuplot_string(s.name +
                           ": signed gains, 95% intervals (interval across 0: sign unsure)") +
            "\n"
            "set xlabel 'distinct gain (by spatial frequency)'\nset ylabel 'gain'\nset grid\n"
            "set xzeroaxis lt -1\n"
            "plot 'gains.dat' using 1:3:4 with yerrorbars title 'model gain +- radius', \\\n"
            "     'gains.dat' using 1:5 with points pt 3 ps 1.5 title 'true gain'\n");
  }
  // ---- figures 8 / 13 / 14: final profiles per arm with the initial disturbance
  if (!r.records.empty()) {
    std::ostringstream d;
    d << "# position disturbance";
    for (const auto& rec : r.records) d << " " << rec.metrics().name;
    d << "\n";
    const auto& d0 = r.records.front().disturbance();
    for (Eigen::Index i = 0; i < d0.size(); ++i) {
      d << i + 1 << " " << d0(i);
      for (const auto& rec : r.records)
        d << " " << (rec.final_output().size() > i ? rec.final_output()(i) : NAN);
      d << "\n";
    }
    write_file(figs / "final_profiles.dat", d.str());
    std::string gp =
        "# Paper Figures 8/13/14: steady-state profiles after control, initial disturbance "
        "dotted.\n"
        "set terminal svg size 800,500 dynamic background rgb 'white'\n"
        "set termoption noenhanced\n"
        "set output 'final_profiles.svg'\n"
        "set title " +
        gnuplot_string(s.name + ": final profiles") +
        "\nset xlabel 'position'\nset ylabel 'y'\n"
        "set grid\nset key outside right\n"
        "plot 'final_profiles.dat' using 1:2 with lines dt 3 lw 2 title 'initial disturbance'";
    for (std::size_t a = 0; a < r.records.size(); ++a)
      gp += ", \\\n     'final_profiles.dat' using 1:" + std::to_string(a + 3) +
            " with linespoints lw 2 title " + gnuplot_string(r.records[a].metrics().name);
    write_file(figs / "final_profiles.gp", gp + "\n");
  }
  // ---- figures 9-11: time responses per arm
  for (const auto& rec : r.records) {
    if (rec.times().empty()) continue;
    const std::string name = rec.metrics().name;
    std::ostringstream d;
    for (std::size_t k = 0; k < rec.times().size(); ++k) {
      d << rec.times()[k];
      for (Eigen::Index i = 0; i < rec.outputs()[k].size(); ++i) d << " " << rec.outputs()[k](i);
      for (Eigen::Index i = 0; i < rec.inputs()[k].size(); ++i) d << " " << rec.inputs()[k](i);
      d << "\n";
    }
    write_file(figs / ("time_" + name + ".dat"), d.str());
    const long n = rec.outputs().front().size();
    const long shown = std::min<long>(n, 12);  // a readable number of traces
    const long stride = std::max<long>(1, n / shown);
    const std::string data = gnuplot_string("time_" + name + ".dat");
    std::string gp =
        "# Paper Figures 9-11: time response of the profile (top) and inputs (bottom).\n"
        "set terminal svg size 900,700 dynamic background rgb 'white'\n"
        "set termoption noenhanced\n"
        "set output " +
        gnuplot_string("time_" + name + ".svg") +
        "\n"
        "set multiplot layout 2,1 title " +
        gnuplot_string(s.name + ", " + name) +
        "\n"
        "set grid\nunset key\nset ylabel 'y (noise free)'\n"
        "plot for [i=2:" +
        std::to_string(n + 1) + ":" + std::to_string(stride) + "] " + data +
        " using 1:i with lines\n"
        "set xlabel 'time'\nset ylabel 'applied u'\n"
        "plot for [i=" +
        std::to_string(n + 2) + ":" + std::to_string(2 * n + 1) + ":" + std::to_string(stride) +
        "] " + data +
        " using 1:i with lines\n"
        "unset multiplot\n";
    write_file(figs / ("time_" + name + ".gp"), gp);
  }
  // ---- spatial spectra and time x position maps per arm (report_spectrum.cpp, report_maps.cpp)
  for (const auto& sp : spectra) report_detail::write_spectrum_figure(figs, s, sp);
  for (const auto& rec : r.records) report_detail::write_map_figure(figs, s, rec);

  // ---- report.md
  {
    std::ostringstream md;
    md << "# cdlab report: " << s.name << "\n\n";
    md << report_detail::ten_second_summary(s, r);
    md << s.description << "\n\n";
    md << "Seed " << r.seed << " (every random draw derives from it; rerun with `cdlab run "
       << s.name << " --seed " << r.seed << "`).\n\n";
    md << "## Identification (paper Table 1, Figure " << (s.plant.n == 5 ? "6" : "12") << ")\n\n";
    md << "Mode: " << s.identification.mode << ". Parameters c: ";
    for (Eigen::Index i = 0; i < r.model.parameters.size(); ++i)
      md << (i ? ", " : "") << fixed(r.model.parameters(i));
    md << " (true: ";
    for (Eigen::Index i = 0; i < s.plant.parameters.size(); ++i)
      md << (i ? ", " : "") << fixed(s.plant.parameters(i));
    md << "). tau = " << fixed(r.model.tau) << ", theta = " << fixed(r.model.theta) << ".\n\n";
    md << "| gain | model | 95% radius | true | sign known | sign right |";
    const bool paper_gains = !s.paper.model_gains.empty();
    if (paper_gains) md << " paper model | paper radius |";
    md << "\n|---|---|---|---|---|---|" << (paper_gains ? "---|---|" : "") << "\n";
    int unsure = 0, wrong = 0;
    for (Eigen::Index i = 0; i < r.model.gains.size(); ++i) {
      const bool conf = r.model.confident[static_cast<std::size_t>(i)];
      const bool right = i < r.true_gains.size() && r.model.gains(i) * r.true_gains(i) > 0;
      unsure += !conf;
      wrong += !right;
      md << "| " << i + 1 << " | " << fixed(r.model.gains(i)) << " | "
         << fixed(r.model.gain_radius(i)) << " | "
         << (i < r.true_gains.size() ? fixed(r.true_gains(i)) : "—") << " | "
         << (conf ? "yes" : "no") << " | " << (right ? "yes" : "**no**") << " |";
      if (paper_gains)
        md << " "
           << (static_cast<std::size_t>(i) < s.paper.model_gains.size()
                   ? fixed(s.paper.model_gains[static_cast<std::size_t>(i)])
                   : "—")
           << " | "
           << (static_cast<std::size_t>(i) < s.paper.gain_radius.size()
                   ? fixed(s.paper.gain_radius[static_cast<std::size_t>(i)])
                   : "—")
           << " |";
      md << "\n";
    }
    md << "\n"
       << unsure << " of " << r.model.gains.size() << " distinct gains are not known with "
       << "confidence; " << wrong << (wrong == 1 ? " has" : " have") << " the wrong sign.\n\n";
    md << "![gains](figures/gains.svg)\n\n";
    md << "## Controller designs\n\n";
    md << "Each controller instance's design for the identified model, as it reports it";
    md << (s.paper.design.empty() ? "" : "; the paper's value beside a fact it gives") << ".\n\n";
    for (const auto& [instance, report] : r.designs) {
      const auto spec = s.controllers.find(instance);
      md << "### " << instance;
      if (spec != s.controllers.end() && spec->second.kind != instance)
        md << " (" << spec->second.kind << ")";
      md << "\n\n";
      if (report.empty()) {
        md << "No design facts reported.\n\n";
        continue;
      }
      const auto paper = s.paper.design.find(instance);
      md << "| fact | value | unit | paper |\n|---|---|---|---|\n";
      for (const auto& f : report.facts) {
        std::string value;
        for (std::size_t i = 0; i < f.values.size(); ++i)
          value += (i ? ", " : "") + general(f.values[i]);
        if (!f.text.empty()) value += value.empty() ? f.text : " (" + f.text + ")";
        std::string reference = "—";
        if (paper != s.paper.design.end())
          if (const auto p = paper->second.find(f.name); p != paper->second.end())
            reference = general(p->second);
        md << "| " << f.name << " | " << table_cell(value) << " | " << table_cell(f.unit) << " | "
           << reference << " |\n";
      }
      // A fact the paper gives that the controller does not report.
      if (paper != s.paper.design.end())
        for (const auto& [fact, value] : paper->second)
          if (report.find(fact) == nullptr)
            md << "| " << fact << " | — | — | " << general(value) << " |\n";
      md << "\n";
    }
    md << "## Closed loop (paper Table " << (s.plant.n == 5 ? "2" : "3") << ")\n\n";
    md << "| arm | controller | constraint set | model | sigma initial | 2-sigma initial | "
          "sigma final | 2-sigma final | paper sigma | settled | duration | max abs u | "
          "max bending | commands breaking a limit |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& a : r.arms) {
      const auto limits = report_detail::limit_use(s, a);
      const auto near = [](double value, bool is_near) {
        return is_near ? "**" + fixed(value) + "**" : fixed(value);
      };
      md << "| " << table_cell(a.name) << " | " << table_cell(a.controller) << " | "
         << table_cell(a.constraint_set) << " | " << table_cell(a.model) << " | "
         << fixed(a.sigma_initial) << " | " << fixed(a.two_sigma_initial) << " | "
         << report_detail::sigma_final_cell(a, false) << " | "
         << report_detail::sigma_final_cell(a, true) << " | " << paper_sigma(s, a.name) << " | "
         << (a.settled ? "yes" : "**no**") << " | " << fixed(a.duration, 1) << " | "
         << near(a.max_abs_u, limits.near_u) << " | " << near(a.max_bending, limits.near_bending)
         << " | " << a.constraint_violations << " |\n";
    }
    md << "\nAn unsettled arm shows the range of its profile's sigma (2-sigma) over its last "
          "settle window. Bold max abs u / max bending: at or within "
       << fixed(100.0 * (1.0 - report_detail::kNearLimit), 0)
       << "% of the constraint set's limit (max(|u_min|, |u_max|), l_b).\n";
    md << "\nPaper initial disturbance sigma: " << paper_sigma(s, "initial")
       << ". A single run matches the paper in kind (ordering, ratios), not digit for digit: "
          "disturbance and noise are random.\n\n";
    md << "![final profiles](figures/final_profiles.svg)\n\n";
    for (const auto& rec : r.records) {
      const auto m = rec.metrics();
      md << "![" << m.name << "](figures/time_" << m.name << ".svg)\n\n";
      for (const auto& e : rec.events())
        md << "- event at t = " << fixed(e.t, 1) << " (k = " << e.k << "): " << e.kind << " "
           << e.detail << "\n";
    }
    md << report_detail::spectrum_markdown(spectra);
    md << report_detail::maps_markdown(r);
    md << report_detail::diagnosis_section(figs, s, r);
    write_file(dir / "report.md", md.str());
  }

  // The scripts name their files relative to the figures folder.
  std::vector<std::string> scripts;
  for (const auto& e : fs::directory_iterator(figs))
    if (e.path().extension() == ".gp") scripts.push_back(e.path().filename().string());
  std::sort(scripts.begin(), scripts.end());
  return draw_gnuplot(figs.string(), scripts, "run folder");
}

}  // namespace cdlab::orchestrator

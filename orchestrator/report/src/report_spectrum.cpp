// The spatial power spectrum of each arm's final profile, split into the band its controller
// manipulates and the band it leaves alone (spectrum.hpp has the normalisation).
//
// Which directions a controller manipulates comes from its design report, never from its
// kind's name (any registered kind works the same way):
//   "direction_status"        one entry per model direction; "controlled" ones are moved
//   "mode_status"             one entry per mode (distinct gain); "controlled" ones are moved
//   "manipulated_directions"  text "all": every direction is moved
// An external controller, or one whose report says none of these, leaves the band unknown.

#include <cmath>
#include <map>
#include <optional>
#include <sstream>

#include "cdlab/config/true_model.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/text_format.hpp"
#include "cdlab/report/gnuplot.hpp"
#include "report_parts.hpp"

namespace cdlab::orchestrator::report_detail {
using core::fixed;
using core::general;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ',')) out.push_back(item);
  return out;
}

/// The controller instance in charge at the end of the arm: the target of the last swap the
/// arm recorded (scheduled in the scenario or requested live with `cdlab swap`), else the
/// arm's first controller.
std::string final_controller(const config::ArmSpec& arm, const experiment::ArmRecorder& rec) {
  std::string c = arm.controller;
  for (const auto& e : rec.events())
    if (e.kind == "swap" && !e.to.empty()) c = e.to;
  return c;
}

struct Band {
  bool known = false;
  std::vector<bool> columns;  ///< per column of the model's directions
  std::string source;         ///< how it was found, or why unknown
};

/// The model directions (columns of R, or of the model's U) the controller's design moves.
Band manipulated_columns(const core::DesignReport& report, const core::ProcessModel& model,
                         const std::string& instance) {
  const int n = model.n;
  Band b;
  if (const auto* f = report.find("manipulated_directions"); f != nullptr && f->text == "all") {
    b.known = true;
    b.columns.assign(static_cast<std::size_t>(n), true);
    b.source = instance + ": every direction (design fact manipulated_directions = all)";
    return b;
  }
  if (const auto* f = report.find("direction_status"); f != nullptr) {
    const auto status = split_commas(f->text);
    if (static_cast<int>(status.size()) != n) {
      b.source = instance + ": direction_status has " + std::to_string(status.size()) +
                 " entries, expected n = " + std::to_string(n);
      return b;
    }
    b.known = true;
    int moved = 0;
    for (const auto& st : status) {
      b.columns.push_back(st == "controlled");
      moved += st == "controlled";
    }
    b.source = instance + ": the " + std::to_string(moved) + " of " + std::to_string(n) +
               " directions its design controls (design fact direction_status)";
    return b;
  }
  if (const auto* f = report.find("mode_status"); f != nullptr) {
    const auto status = split_commas(f->text);
    const bool circulant = model.structure == core::StructureKind::circulant;
    const int modes = circulant ? core::distinct_gain_count(n) : n;
    if (static_cast<int>(status.size()) != modes) {
      b.source = instance + ": mode_status has " + std::to_string(status.size()) +
                 " entries, expected " + std::to_string(modes);
      return b;
    }
    b.known = true;
    int moved = 0;
    for (int j = 0; j < n; ++j) {
      const int mode = circulant ? core::frequency_of_column(n, j) : j;
      const bool on = status[static_cast<std::size_t>(mode)] == "controlled";
      b.columns.push_back(on);
      moved += on;
    }
    b.source = instance + ": the " + std::to_string(moved) + " of " + std::to_string(n) +
               " directions of its controlled modes (design fact mode_status)";
    return b;
  }
  b.source = instance + ": its design report does not say which directions it moves";
  return b;
}

/// The kept profiles of the arm's last settle window, its last W samples (t_k = k Ts, the
/// arm ran duration = samples x Ts); the final profile when no series was kept.
std::vector<Eigen::VectorXd> window_profiles(const config::Scenario& s,
                                             const experiment::ArmRecorder& rec, double end) {
  std::vector<Eigen::VectorXd> out;
  const double ts = s.plant.sample_time;
  const double start = end - static_cast<double>(experiment::settle_rule(s).window_samples) * ts;
  for (std::size_t k = 0; k < rec.times().size(); ++k)
    if (rec.times()[k] >= start - 0.5 * ts) out.push_back(rec.outputs()[k]);
  if (out.empty() && rec.final_output().size() > 0) out.push_back(rec.final_output());
  return out;
}

std::string pct(double part, double total) {
  return total > 0.0 ? fixed(100.0 * part / total, 1) + "%" : "—";
}

}  // namespace

std::vector<ArmSpectrum> arm_spectra(const config::Scenario& s,
                                     const experiment::ExperimentResult& r) {
  std::vector<ArmSpectrum> out;
  const int n = s.plant.n;
  const bool circulant = s.plant.structure == core::StructureKind::circulant;
  const SpectralBasis basis =
      circulant ? fourier_basis(n) : direction_basis(core::pseudo_svd(s.plant.true_matrix()).u);
  // Oracle arms design for the plant's own model (config::true_model), whose directions the
  // band is taken in.
  std::optional<core::ProcessModel> true_model;
  for (const auto& rec : r.records) {
    const auto m = rec.metrics();
    ArmSpectrum a;
    a.arm = m.name;
    a.controller = m.controller;
    a.basis = circulant ? "fourier" : "pseudo-svd";
    const double end = m.duration > 0.0 ? m.duration : s.run.max_duration;
    const auto profiles = window_profiles(s, rec, end);
    const config::ArmSpec* spec = nullptr;
    for (const auto& arm : s.run.arms)
      if (arm.name == m.name) spec = &arm;
    Band band;
    if (spec == nullptr) {
      band.source = "arm not in the scenario";
    } else {
      a.controller = final_controller(*spec, rec);
      const auto cs = s.controllers.find(a.controller);
      if (cs == s.controllers.end()) {
        band.source = a.controller + ": not a controller instance of the scenario";
      } else if (cs->second.external()) {
        band.source =
            a.controller + ": external controller, its manipulated directions are " + "not known";
      } else {
        const bool oracle = spec->model == "true";
        if (oracle && !true_model) true_model = config::true_model(s);
        // An oracle arm's designs are those for the true model, which both paths keep per arm.
        static const std::map<std::string, core::DesignReport> kNone;
        const auto kept = oracle ? r.arm_designs.find(spec->name) : r.arm_designs.end();
        const auto& designs =
            !oracle ? r.designs : (kept != r.arm_designs.end() ? kept->second : kNone);
        const core::ProcessModel& model = oracle ? *true_model : r.model;
        const auto d = designs.find(a.controller);
        if (d == designs.end() || d->second.empty())
          band.source = a.controller + ": no design report";
        else if (model.n != n)
          band.source = a.controller + ": model size differs from the plant's";
        else
          band = manipulated_columns(d->second, model, a.controller);
        if (band.known && oracle) band.source += ", designed for the true model";
        if (band.known && !(circulant && model.structure == core::StructureKind::circulant)) {
          // The model's directions are not the plant's: project on the span of its moved ones.
          const Eigen::MatrixXd dirs = model.structure == core::StructureKind::circulant
                                           ? core::real_fourier_matrix(n)
                                           : model.u;
          Eigen::MatrixXd moved(n, 0);
          for (int j = 0; j < n; ++j)
            if (band.columns[static_cast<std::size_t>(j)]) {
              moved.conservativeResize(Eigen::NoChange, moved.cols() + 1);
              moved.col(moved.cols() - 1) = dirs.col(j);
            }
          // Orthonormal columns spanning them (a model's U is orthonormal up to rounding).
          Eigen::MatrixXd q = moved;
          if (moved.cols() > 0)
            q = moved.householderQr().householderQ() * Eigen::MatrixXd::Identity(n, moved.cols());
          a.spectrum = spatial_spectrum(profiles, basis, q);
          a.band_source = band.source;
          out.push_back(std::move(a));
          continue;
        }
      }
    }
    a.band_source = band.source;
    a.spectrum = band.known ? spatial_spectrum(profiles, basis, band.columns)
                            : spatial_spectrum(profiles, basis);
    out.push_back(std::move(a));
  }
  return out;
}

json spectrum_json(const ArmSpectrum& a) {
  const SpatialSpectrum& sp = a.spectrum;
  json j;
  j["basis"] = a.basis;
  j["component"] = a.basis == "fourier" ? "spatial_frequency" : "direction";
  j["samples"] = sp.samples;
  j["power"] = std::vector<double>(sp.power.data(), sp.power.data() + sp.power.size());
  j["total"] = sp.total;
  j["controller"] = a.controller;
  j["band_known"] = sp.band_known;
  j["band_source"] = a.band_source;
  if (sp.band_known) {
    const auto band = [&](double p) {
      return json{{"power", p},
                  {"share", sp.total > 0.0 ? p / sp.total : 0.0},
                  {"two_sigma", 2.0 * std::sqrt(p)}};
    };
    j["manipulated"] = band(sp.manipulated);
    j["left_alone"] = band(sp.left_alone);
    j["manipulated_share"] = std::vector<double>(
        sp.manipulated_share.data(), sp.manipulated_share.data() + sp.manipulated_share.size());
  } else {
    j["manipulated"] = nullptr;
    j["left_alone"] = nullptr;
    j["manipulated_share"] = nullptr;
  }
  return j;
}

void write_spectrum_figure(const fs::path& figs, const config::Scenario& s, const ArmSpectrum& a) {
  const SpatialSpectrum& sp = a.spectrum;
  const bool fourier = a.basis == "fourier";
  std::ostringstream d;
  d << "# component power manipulated_share (component: "
    << (fourier ? "spatial frequency k" : "direction, 1-based") << ")\n";
  for (Eigen::Index c = 0; c < sp.power.size(); ++c)
    d << (fourier ? c : c + 1) << " " << sp.power(c) << " "
      << (sp.band_known ? sp.manipulated_share(c) : NAN) << "\n";
  const std::string stem = "spectrum_" + a.arm;
  write_file(figs / (stem + ".dat"), d.str());
  std::string title = s.name + ", " + a.arm + ": spatial power spectrum over the last window";
  std::string sub;
  if (sp.band_known)
    sub = "manipulated " + pct(sp.manipulated, sp.total) + ", left alone " +
          pct(sp.left_alone, sp.total) + " of the mean square " + general(sp.total);
  else
    sub = "band unknown: " + a.band_source;
  const std::string data = gnuplot_string(stem + ".dat");
  // A log axis down to 1e-9 of the largest power: a direction the controller has cancelled
  // to rounding level (1e-30) would otherwise squash the rest; such bars stand at the floor.
  const double top = sp.power.size() > 0 ? sp.power.maxCoeff() : 0.0;
  const double lowest = top > 0.0 && std::isfinite(top) ? 1e-9 * top : 1e-300;
  const std::string floor =
      "floor = " + general(lowest, 6) + "\n" +
      (top > 0.0 && std::isfinite(top) ? "set yrange [floor:" + general(2.0 * top, 6) + "]\n"
                                       : std::string());
  std::string gp =
      "# Spatial power spectrum of the arm's profile over its last settle window: power per\n"
      "# component (mean square, profile units^2; the powers sum to sigma_final^2), the band\n"
      "# its controller manipulates in blue, the band it leaves alone in red. The axis ends at\n"
      "# 1e-9 of the largest power; powers below it are drawn at it.\n"
      "set terminal svg size 800,500 dynamic background rgb 'white'\n"
      "set termoption noenhanced\n"
      "set output " +
      gnuplot_string(stem + ".svg") + "\nset title " + gnuplot_string(title) + " . \"\\n\" . " +
      gnuplot_string(sub) + "\nset xlabel " +
      gnuplot_string(fourier ? "spatial frequency k (cycles across the width)"
                             : "direction of the plant (pseudo-SVD, by decreasing |gain|)") +
      "\nset ylabel 'power (profile units^2)'\n"
      "set logscale y 10\nset grid\nset key below\n" +
      floor +
      "set style fill solid 0.7 border -1\nset boxwidth 0.8\n"
      "set xrange [" +
      std::to_string(fourier ? -1 : 0) + ":" + std::to_string(sp.power.size() + (fourier ? 0 : 1)) +
      "]\n";
  if (sp.band_known)
    gp += "plot " + data +
          " using 1:($2 > floor ? $2 : floor) with boxes lc rgb '#d62728' title 'left alone', \\\n"
          "     " +
          data +
          " using 1:($2*$3 > floor ? $2*$3 : ($3 > 0.5 ? floor : 1/0)) with boxes lc rgb '#1f77b4' "
          "title "
          "'manipulated by the controller'\n";
  else
    gp += "plot " + data +
          " using 1:($2 > floor ? $2 : floor) with boxes lc rgb '#7f7f7f' title 'band unknown'\n";
  write_file(figs / (stem + ".gp"), gp);
}

std::string spectrum_markdown(const std::vector<ArmSpectrum>& spectra) {
  if (spectra.empty()) return {};
  std::ostringstream md;
  md << "## Spatial spectrum of the final profile\n\n"
     << "The profile over each arm's last settle window projected on the plant's spatial "
        "directions (real Fourier basis for a circulant plant, pseudo-SVD directions "
        "otherwise), split into the band its controller manipulates and the band it leaves "
        "alone. Power is mean square (profile units^2); the bands sum to sigma_final^2 when "
        "every sample is kept. A band's 2-sigma is 2 sqrt(power).\n\n";
  md << "| arm | controller at the end | manipulated: 2-sigma | share | left alone: 2-sigma | "
        "share | band |\n|---|---|---|---|---|---|---|\n";
  for (const auto& a : spectra) {
    const auto& sp = a.spectrum;
    md << "| " << table_cell(a.arm) << " | " << table_cell(a.controller) << " | ";
    if (sp.band_known)
      md << fixed(2.0 * std::sqrt(sp.manipulated)) << " | " << pct(sp.manipulated, sp.total)
         << " | " << fixed(2.0 * std::sqrt(sp.left_alone)) << " | " << pct(sp.left_alone, sp.total)
         << " | ";
    else
      md << "— | — | — | — | ";
    md << table_cell(a.band_source) << " |\n";
  }
  md << "\n";
  for (const auto& a : spectra)
    md << "![spectrum " << a.arm << "](figures/spectrum_" << a.arm << ".svg)\n\n";
  return md.str();
}

}  // namespace cdlab::orchestrator::report_detail

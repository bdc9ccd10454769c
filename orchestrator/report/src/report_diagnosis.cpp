// The per-direction diagnosis of the run folder (report_parts.hpp declares it).

#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "cdlab/core/text_format.hpp"
#include "cdlab/report/gnuplot.hpp"
#include "report_parts.hpp"

namespace cdlab::orchestrator::report_detail {
using core::fixed;
using core::general;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// The cause classes of diagnosis.hpp with their figure colours (colour-blind safe pairs).
struct CauseStyle {
  const char* cause;
  const char* colour;
};
constexpr std::array<CauseStyle, 5> kCauses{{{"stable", "#1a9850"},
                                             {"not controlled", "#999999"},
                                             {"wrong sign", "#d73027"},
                                             {"over-inversion", "#fc8d59"},
                                             {"too fast for delay", "#7b3294"}}};

int cause_code(const std::string& cause) {
  for (std::size_t i = 0; i < kCauses.size(); ++i)
    if (cause == kCauses[i].cause) return static_cast<int>(i);
  return -1;
}

json finite_or_null(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

/// The model an arm designs for, as in the arms themselves. An arm that recorded a swap
/// (scheduled or live) is diagnosed for the controller it started with, and says so.
std::vector<experiment::ArmDiagnosis> diagnose(const config::Scenario& s,
                                               const experiment::ExperimentResult& r) {
  auto out = experiment::diagnose_arms(s, r.model);
  for (auto& d : out) {
    if (!d.diagnosed || !d.note.empty()) continue;
    for (const auto& rec : r.records) {
      if (rec.metrics().name != d.arm) continue;
      for (const auto& e : rec.events())
        if (e.kind == "swap") d.note = "the controller active from t = 0; the arm swapped later";
    }
  }
  return out;
}

std::string time_text(const experiment::DirectionDiagnosis& d) {
  std::string out;
  if (!std::isfinite(d.efold_time))
    out = "marginal";
  else
    out = std::string(d.stable ? "decays" : "grows") + " by e in " + general(d.efold_time);
  if (d.period > 0.0) out += ", period " + general(d.period);
  return out;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  if (!out) throw std::runtime_error("cannot write " + p.string());
  out << text;
}

}  // namespace

json diagnosis_json(const experiment::ArmDiagnosis& d) {
  json out = json::array();
  for (const auto& x : d.directions) {
    out.push_back({{"direction", x.direction},
                   {"column", x.column},
                   {"frequency", x.frequency >= 0 ? json(x.frequency) : json(nullptr)},
                   {"multiplicity", x.multiplicity},
                   {"spatial_frequency", x.spatial_frequency},
                   {"true_gain", x.true_gain},
                   {"model_gain", x.model_gain},
                   {"model_radius", x.model_radius},
                   {"gain_ratio", x.gain_ratio},
                   {"coupling", finite_or_null(x.coupling)},
                   {"controlled", x.controlled},
                   {"critical_gain_ratio",
                    x.controlled ? finite_or_null(x.critical_gain_ratio) : json(nullptr)},
                   {"spectral_radius", x.spectral_radius},
                   {"stable", x.stable},
                   {"efold_time", finite_or_null(x.efold_time)},
                   {"period", x.period > 0.0 ? json(x.period) : json(nullptr)},
                   {"cause", x.cause}});
  }
  return out;
}

void add_diagnosis(json& arms, const config::Scenario& s, const experiment::ExperimentResult& r) {
  const auto diagnoses = diagnose(s, r);
  for (auto& arm : arms) {
    arm["diagnosis"] = json::array();
    arm["diagnosis_note"] = "not diagnosed: the arm is not in the scenario";
    for (const auto& d : diagnoses) {
      if (!arm.contains("name") || arm["name"] != d.arm) continue;
      arm["diagnosis"] = diagnosis_json(d);
      arm["diagnosis_note"] = d.note;
    }
  }
}

std::string diagnosis_section(const fs::path& figs, const config::Scenario& s,
                              const experiment::ExperimentResult& r) {
  const auto diagnoses = diagnose(s, r);
  std::ostringstream md;
  md << "## Closed-loop diagnosis per direction\n\n"
     << "Each direction's loop, linearised (no limit binding, as the QPF's unconstrained scan), "
        "for the TRUE plant (tau = "
     << general(s.plant.tau) << ", theta = " << general(s.plant.theta)
     << ", Ts = " << general(s.plant.sample_time)
     << ") under the law the arm's controller designed for its model. Ratio = true gain / model "
        "gain; r_c = the ratio at which the loop first becomes unstable (its gain margin). "
        "Causes: *wrong sign* (ratio <= 0), *over-inversion* (ratio > r_c > 1: model gain too "
        "small), *too fast for delay* (unstable with r_c <= 1: unstable even with the right "
        "gain), *stable*, *not controlled* (left alone; the open loop). "
        "`experiment/include/cdlab/experiment/diagnosis.hpp` has the equations.\n\n";
  const bool circulant = s.plant.structure == core::StructureKind::circulant;
  for (const auto& d : diagnoses) {
    md << "### " << d.arm << " (" << d.controller << ", " << d.model << " model)\n\n";
    if (!d.diagnosed) {
      md << d.note << "\n\n";
      continue;
    }
    if (!d.note.empty()) md << "Note: " << d.note << ".\n\n";
    int unstable = 0;
    for (const auto& x : d.directions) unstable += !x.stable;
    md << unstable << " of " << d.directions.size() << " directions unstable.\n\n";
    md << "| direction | " << (circulant ? "k (x columns)" : "nu, coupling")
       << " | true gain | model gain | ratio | r_c | spectral radius | time | cause |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& x : d.directions) {
      md << "| " << x.direction << " | ";
      if (circulant)
        md << x.frequency << " (x" << x.multiplicity << ")";
      else
        md << fixed(x.spatial_frequency, 3) << ", " << general(x.coupling, 2);
      md << " | " << fixed(x.true_gain) << " | " << fixed(x.model_gain) << " | "
         << general(x.gain_ratio) << " | "
         << (!x.controlled                          ? "—"
             : std::isfinite(x.critical_gain_ratio) ? general(x.critical_gain_ratio)
                                                    : "inf")
         << " | " << fixed(x.spectral_radius, 5) << " | " << time_text(x) << " | "
         << (x.stable ? x.cause : "**" + x.cause + "**") << " |\n";
    }
    md << "\n";

    // Figure: spectral radius per direction, coloured by cause, with the unit line.
    const std::string base = "diagnosis_" + d.arm;
    std::ostringstream dat;
    dat << "# direction spectral_radius cause_code (";
    for (std::size_t i = 0; i < kCauses.size(); ++i)
      dat << (i ? ", " : "") << i << " = " << kCauses[i].cause;
    dat << ")\n";
    std::array<bool, kCauses.size()> present{};
    for (const auto& x : d.directions) {
      const int c = cause_code(x.cause);
      if (c >= 0) present[static_cast<std::size_t>(c)] = true;
      dat << x.direction << " " << x.spectral_radius << " " << c << "\n";
    }
    write_text(figs / (base + ".dat"), dat.str());
    const std::string data = gnuplot_string(base + ".dat");
    std::string gp =
        "# Per-direction closed-loop diagnosis: spectral radius of each direction's loop.\n"
        "set terminal svg size 800,450 dynamic background rgb 'white'\n"
        "set termoption noenhanced\n"
        "set output " +
        gnuplot_string(base + ".svg") + "\nset title " +
        gnuplot_string(s.name + ", " + d.arm + ": closed-loop spectral radius per direction") +
        "\nset xlabel " +
        gnuplot_string(circulant ? "direction (distinct gain, by spatial frequency)"
                                 : "direction (column of the model's U, V)") +
        "\nset ylabel 'spectral radius'\nset grid\nset key outside right\n"
        // keep the unit line clear of the frame when every radius is below it
        "set offsets 0, 0, graph 0.05, graph 0.05\n"
        "set xrange [0.5:" +
        std::to_string(d.directions.size()) + ".5]\n" +
        (d.directions.size() <= 30 ? "set xtics 1\n" : "") +
        "plot 1 with lines dt 2 lw 2 lc rgb 'black' title 'unit circle (|z| = 1)'";
    for (std::size_t i = 0; i < kCauses.size(); ++i) {
      if (!present[i]) continue;
      gp += ", \\\n     " + data + " using 1:($3 == " + std::to_string(i) +
            " ? $2 : 1/0) with points pt 7 ps 1.4 lc rgb " + gnuplot_string(kCauses[i].colour) +
            " title " + gnuplot_string(kCauses[i].cause);
    }
    write_text(figs / (base + ".gp"), gp + "\n");
    md << "![diagnosis " << d.arm << "](figures/" << base << ".svg)\n\n";
  }
  return md.str();
}

}  // namespace cdlab::orchestrator::report_detail

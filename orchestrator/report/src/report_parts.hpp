#pragma once
// Pieces of the run folder written by report.cpp (private to cdlab_report): the ten-second
// summary, the spatial spectra, the time x position maps, the per-direction diagnosis, and the
// helpers they share with report.cpp. docs/DESIGN.md §10.1 lists what each writes.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/diagnosis.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "cdlab/report/spectrum.hpp"

namespace cdlab::orchestrator::report_detail {

/// A markdown table cell: "—" when empty, '|' escaped, line breaks as spaces.
std::string table_cell(const std::string& text);
/// Writes `text` to `p`; throws std::runtime_error naming the path when it cannot.
void write_file(const std::filesystem::path& p, const std::string& text);

// ---- limits (report_summary.cpp)

/// An arm "nearly reached" a limit when its largest |u| is at least kNearLimit of the larger
/// magnitude of u_min and u_max, or its largest |bending| at least kNearLimit of bend_limit.
inline constexpr double kNearLimit = 0.95;

struct LimitUse {
  double u = 0.0;        ///< max_abs_u / max(|u_min|, |u_max|) (0 when both limits are 0)
  double bending = 0.0;  ///< max_bending / bend_limit (0 when bend_limit is 0)
  bool near_u = false;
  bool near_bending = false;
  bool broke = false;  ///< constraint_violations > 0
};
LimitUse limit_use(const config::Scenario& s, const experiment::ArmMetrics& a);

/// The opening lines of report.md: the winner (lowest 2-sigma final), its margin over the
/// runner-up and the initial disturbance, arms that broke or nearly reached a limit, arms that
/// did not settle. Markdown, ends with a blank line.
std::string ten_second_summary(const config::Scenario& s, const experiment::ExperimentResult& r);

/// The sigma cell of an arm: sigma_final, or "unsettled a–b" (its last window's range).
std::string sigma_final_cell(const experiment::ArmMetrics& a, bool two_sigma);

// ---- spatial spectra (report_spectrum.cpp)

struct ArmSpectrum {
  std::string arm;
  std::string controller;  ///< instance in charge at the end of the arm
  std::string basis;       ///< "fourier" or "pseudo-svd"
  /// How the manipulated band was found ("svd direction_status", ...) or why it is unknown.
  std::string band_source;
  SpatialSpectrum spectrum;
};
/// The spectrum of every arm's profile over its last settle window (the kept samples there;
/// the final profile when no series was kept).
std::vector<ArmSpectrum> arm_spectra(const config::Scenario& s,
                                     const experiment::ExperimentResult& r);
/// summary.json arms[].spectrum.
nlohmann::json spectrum_json(const ArmSpectrum& a);
/// figures/spectrum_<arm>.dat and .gp.
void write_spectrum_figure(const std::filesystem::path& figs, const config::Scenario& s,
                           const ArmSpectrum& a);
/// The "Spatial spectrum" section of report.md (table of band powers, one figure per arm).
std::string spectrum_markdown(const std::vector<ArmSpectrum>& spectra);

// ---- time x position maps (report_maps.cpp)

/// At most this many times and positions in a map (the kept series is thinned to it).
inline constexpr long kMapMaxTimes = 600;
inline constexpr long kMapMaxPositions = 500;
/// figures/map_<arm>.dat and .gp: heat maps of the profile and of the applied actuators.
/// Nothing when the arm kept no series.
void write_map_figure(const std::filesystem::path& figs, const config::Scenario& s,
                      const experiment::ArmRecorder& rec);
/// The "Time x position maps" section of report.md.
std::string maps_markdown(const experiment::ExperimentResult& r);

// ---- per-direction closed-loop diagnosis (report_diagnosis.cpp; experiment/diagnosis.hpp
// for the theory): the "diagnosis" array of each arm in summary.json (schema in
// docs/DESIGN.md §10.1), a table per arm in report.md and a figure per arm
// (figures/diagnosis_<arm>.svg: spectral radius per direction, the unit line, colour by cause).

/// One arm's directions as a JSON array (one object per direction; infinities become null).
nlohmann::json diagnosis_json(const experiment::ArmDiagnosis& d);

/// Diagnoses every arm of `r` for r.model (or the true model of an oracle arm) and adds
/// "diagnosis" (array, empty when not diagnosed) and "diagnosis_note" (string) to the arm
/// objects of `arms` with the same "name".
void add_diagnosis(nlohmann::json& arms, const config::Scenario& s,
                   const experiment::ExperimentResult& r);

/// Writes figures/diagnosis_<arm>.dat and .gp for every diagnosed arm into `figs` and returns
/// the report.md section (heading, tables, figure links).
std::string diagnosis_section(const std::filesystem::path& figs, const config::Scenario& s,
                              const experiment::ExperimentResult& r);

}  // namespace cdlab::orchestrator::report_detail

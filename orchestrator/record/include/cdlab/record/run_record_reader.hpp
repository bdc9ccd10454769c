#pragma once
// Reading a run record back (run.sqlite, run_record.hpp; docs/DESIGN.md §10): the scenario it
// keeps, and the experiment's result rebuilt from it alone, as `cdlab run` had it in memory
// when it wrote the run folder. The arms' metrics and series come from replaying every
// recorded sample of the arm through experiment::ArmRecorder in sample order, the way the
// sample joiner fed the live one; the replay must give the metrics the live recorder
// recorded (table arm_end) bit for bit, or the record is refused.
//
// The file is untrusted: every message names the file and what is wrong or missing, never
// its contents. The file is opened read-only and never changed.

#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Dense>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"

namespace cdlab::orchestrator {

/// A run record that cannot give the run back: no such file, not an SQLite database, a
/// table or column missing (an older version), a value that does not parse, a run that did
/// not finish, a replay that does not reproduce the recorded metrics. what() names the file.
class RunRecordError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RecordedRun {
  std::string run_id;
  config::Scenario scenario;  ///< parsed from the recorded text (FileAccess::none)
  experiment::ExperimentResult result;
};

/// Reads the run record at `path`. Throws RunRecordError (config::ScenarioError when the
/// recorded scenario text does not parse).
RecordedRun read_run_record(const std::string& path);

/// The inverse of json_array (run_record.hpp): "[1.5,2,nan]" into a vector. Throws
/// std::invalid_argument on anything else (`what` names the value, not its text).
Eigen::VectorXd parse_json_array(std::string_view text, const std::string& what);
/// The inverse of json_matrix: rows of equal length ("[]" is 0 x 0).
Eigen::MatrixXd parse_json_matrix(std::string_view text, const std::string& what);

}  // namespace cdlab::orchestrator

#pragma once
// The options of `cdlab run` over DDS (each names its CLI flag): where the run folder goes,
// the seed, the DDS settings, the children's executables and every timeout of the phases.

#include <cstdint>
#include <optional>
#include <string>

#include "cdlab/core/timeout.hpp"
#include "cdlab/dds/cli_options.hpp"

namespace cdlab::orchestrator {

struct RunOptions {
  std::string out_dir;  ///< run folder
  std::uint64_t seed = 1;
  bool attach = false;  ///< use components already running (other hosts, compose)
  dds::DdsOptions dds;  ///< domain, partition, network
  std::string bin_dir;  ///< where cdlab-plant & co are (default: beside cdlab)
  core::Timeout discovery_timeout{20000};  ///< every component's first Status (--discovery-timeout)
  core::Timeout answer_timeout{30000};  ///< how long a Control may go unanswered (--answer-timeout)
  core::Timeout progress_timeout{30000};  ///< no new sample in identification or an arm
                                          ///< (--progress-timeout)
  core::Timeout design_timeout{60000};    ///< every instance's ControllerDesign after the model
                                          ///< (--design-timeout)
  core::Timeout silence_timeout{10000};   ///< the controller in charge stopped answering the plant
                                          ///< (--silence-timeout)
  core::Timeout heartbeat_timeout{5000};  ///< --attach: a component sent no Status this long
                                          ///< (--heartbeat-timeout)
  int swap_lead = 20;                     ///< live swaps take effect this many samples ahead
  /// The start gate (--wait-readers, --wait-readers-timeout): unset, the scenario's
  /// run.wait_readers and run.wait_readers_timeout.
  std::optional<int> wait_readers;
  std::optional<core::Timeout> wait_readers_timeout;
  bool shutdown_components = true;  ///< SHUTDOWN the children at the end (never in attach)

  /// Throws std::invalid_argument naming the option of a timeout that is not > 0 or a
  /// swap_lead < 1.
  void validate() const;
};

}  // namespace cdlab::orchestrator

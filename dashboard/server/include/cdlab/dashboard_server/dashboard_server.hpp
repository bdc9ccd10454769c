#pragma once
// `cdlab dashboard`: a live page of a running run, served over HTTP by
// cpp-httplib, fed by one more DDS participant on the run's domain and partition.
//
//   GET  /              the page (index.html), /dashboard.js, /dashboard.css, /chart.js: a
//                       fixed table of files read at start (no request names a file)
//   GET  /events        server-sent events: "fast" (profile, input, sample, words) every
//                       `period_ms` when it changed, "slow" (trend, map, designs, events,
//                       controllers) at most every `slow_period_ms` when it changed
//   GET  /state         {"fast": ..., "slow": ...} once (scripts, tests)
//   POST /swap          {"controller", "at_sample", "arm"}: Control SWAP to the orchestrator,
//                       exactly as `cdlab swap` (request_swap, cdlab/remote/remote.hpp); its answer
//   POST /pause, /resume   {"at_sample"} / {}: Control PAUSE / RESUME to the orchestrator, as
//                       `cdlab pause` / `cdlab resume` (request_pause, request_resume)
// Errors are JSON {"error": why} with a 4xx/5xx status. Loopback listeners check the Host
// header; any other listener requires the token printed at start (Authorization: Bearer T,
// or ?token=T for the page and /events, which a browser's EventSource cannot give headers).

#include <string>

#include "cdlab/core/timeout.hpp"
#include "cdlab/dashboard/live_model.hpp"
#include "cdlab/dds/cli_options.hpp"

namespace cdlab::dashboard {

struct DashboardOptions {
  dds::DdsOptions dds;
  std::string listen = "127.0.0.1:8080";  ///< HOST:PORT; port 0: any free port
  std::string web_dir;  ///< the page's files; empty: <executable>/../share/cdlab/dashboard
  std::string chartjs = "/usr/share/javascript/chart.js/chart.min.js";  ///< libjs-chart.js
  /// Require the token on loopback too (other users of the machine reach loopback ports).
  bool require_token = false;
  std::string scenario;      ///< optional: the run's scenario, for a page that joins mid-run
  int period_ms = 100;       ///< fast events: 10 per second (the issue asks >= 10)
  int slow_period_ms = 500;  ///< slow events
  int max_clients = 4;       ///< /events streams at once (each holds a server thread)
  core::Timeout swap_timeout{10000};
  dashboard::ModelSettings model;

  /// Throws std::invalid_argument naming the option: --listen parses, period 10..100 ms,
  /// slow period period..10000 ms, 1..32 clients, the model's settings.
  void validate() const;
};

/// Serves until SIGINT or SIGTERM; prints "cdlab dashboard: http://HOST:PORT/[?token=T]" on
/// stdout once listening. Returns the exit code (0; 1 when it cannot listen or read its files).
int run_dashboard(const DashboardOptions& o);

}  // namespace cdlab::dashboard

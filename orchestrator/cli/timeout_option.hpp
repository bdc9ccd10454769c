#pragma once
// Timeouts on the command line: seconds with fractions, kept in milliseconds (rounded up).

#include <CLI/CLI.hpp>
#include <string>

#include "cdlab/core/timeout.hpp"

namespace cdlab::cli {

core::Timeout from_seconds(double s);
/// `t` in seconds as the help and messages show it ("2", "0.5").
std::string seconds_text(core::Timeout t);

/// --NAME SECONDS (fractions allowed, > 0) into `field`.
void add_timeout(CLI::App& app, const std::string& flag, core::Timeout& field,
                 const std::string& help);

}  // namespace cdlab::cli

#pragma once
// Figures of the run folder and of a sweep are drawn by gnuplot from .dat files, with the .gp
// scripts kept beside them (users restyle and re-run `gnuplot fig8.gp`).

#include <string>
#include <vector>

namespace cdlab::orchestrator {

/// `text` as one single-quoted gnuplot string literal: quotes doubled, control characters
/// (a line break would end the command) turned into spaces. Every string a .gp script gets
/// from a scenario goes through it.
std::string gnuplot_string(const std::string& text);

/// Runs gnuplot on each script in `dir` (file names relative to it, as the scripts name their
/// data), from an argument vector with `dir` as working directory; gnuplot's messages go to
/// dir/gnuplot.log. Returns false, with a warning on stderr naming `what`, when gnuplot is not
/// on PATH or a script fails (the .dat and .gp files stay either way).
bool draw_gnuplot(const std::string& dir, const std::vector<std::string>& scripts,
                  const std::string& what);

}  // namespace cdlab::orchestrator

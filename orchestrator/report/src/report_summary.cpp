// The summary report.md opens with: what a mill engineer wants to know in ten seconds.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "cdlab/core/text_format.hpp"
#include "cdlab/experiment/verdict.hpp"
#include "report_parts.hpp"

namespace cdlab::orchestrator::report_detail {
using core::fixed;
using core::join;

std::string table_cell(const std::string& text) {
  if (text.empty()) return "—";
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    // A line break would end the table row.
    out += c == '\n' || c == '\r' ? ' ' : c;
  }
  return out;
}

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p);
  if (!out) throw std::runtime_error("cannot write " + p.string());
  out << text;
}

LimitUse limit_use(const config::Scenario& s, const experiment::ArmMetrics& a) {
  LimitUse l;
  l.broke = a.constraint_violations > 0;
  const auto it = s.constraint_sets.find(a.constraint_set);
  if (it == s.constraint_sets.end()) return l;
  const core::ConstraintSet& cs = it->second;
  const double u_limit = std::max(std::abs(cs.u_min), std::abs(cs.u_max));
  if (u_limit > 0.0) l.u = a.max_abs_u / u_limit;
  if (cs.bend_limit > 0.0) l.bending = a.max_bending / cs.bend_limit;
  l.near_u = l.u >= kNearLimit;
  l.near_bending = l.bending >= kNearLimit;
  return l;
}

std::string sigma_final_cell(const experiment::ArmMetrics& a, bool two_sigma) {
  const double f = two_sigma ? 2.0 : 1.0;
  if (a.settled) return fixed(two_sigma ? a.two_sigma_final : a.sigma_final);
  return "unsettled: " + fixed(f * a.sigma_window_min) + "–" + fixed(f * a.sigma_window_max);
}

namespace {

std::string percent_below(double better, double worse) {
  if (!(worse > 0.0)) return "";
  return " (" + fixed(100.0 * (worse - better) / worse, 1) + "%)";
}

}  // namespace

std::string ten_second_summary(const config::Scenario& s, const experiment::ExperimentResult& r) {
  std::ostringstream md;
  md << "**Summary** (2-sigma of the profile = 2 x its standard deviation, the figure mills "
        "quote; lower is better).\n\n";
  if (r.arms.empty()) {
    md << "- No closed-loop arm ran.\n\n";
    return md.str();
  }
  // An arm that failed (not finite, or never closed the loop) is said first and is no
  // candidate: crowning it would report a controller that did not control.
  const auto failures = experiment::failed_arms(r);
  const auto failed = [&](const experiment::ArmMetrics& a) {
    return std::any_of(failures.begin(), failures.end(),
                       [&](const experiment::ArmFailure& f) { return f.arm == a.name; });
  };
  for (const auto& f : failures)
    md << "- **Failed: arm " << table_cell(f.arm) << "** " << table_cell(f.why) << ".\n";
  const auto refused = experiment::refused_commands(r);
  if (!refused.empty()) {
    std::vector<std::string> cells;
    for (const auto& line : refused) cells.push_back(table_cell(line));
    md << "- **Refused commands** (the plant's command guard; none applied): " << join(cells)
       << ".\n";
  }
  // The winner is a controller a mill could run: oracle arms (model = "true") design for the
  // plant's own model, which no mill has, so they are ranked apart.
  std::vector<const experiment::ArmMetrics*> order, oracles;
  for (const auto& a : r.arms)
    if (!failed(a)) (a.model == "true" ? oracles : order).push_back(&a);
  const auto lower = [](const auto* x, const auto* y) {
    return x->two_sigma_final < y->two_sigma_final;
  };
  std::stable_sort(order.begin(), order.end(), lower);
  std::stable_sort(oracles.begin(), oracles.end(), lower);
  if (order.empty()) order.swap(oracles);  // only oracle arms: rank them
  if (order.empty()) {
    md << "- **No winner:** no arm closed the loop with finite results.\n\n";
    return md.str();
  }
  const auto& w = *order.front();
  md << "- **Winner: " << table_cell(w.name) << "** (" << table_cell(w.controller) << " at "
     << table_cell(w.constraint_set) << "), 2-sigma " << fixed(w.two_sigma_final)
     << (w.settled ? "" : " (not settled)");
  if (order.size() > 1) {
    const auto& ru = *order[1];
    md << ": " << fixed(ru.two_sigma_final - w.two_sigma_final)
       << percent_below(w.two_sigma_final, ru.two_sigma_final) << " below the runner-up "
       << table_cell(ru.name) << " (" << fixed(ru.two_sigma_final) << ")";
    if (ru.two_sigma_final == w.two_sigma_final) md << " — a tie";
  }
  md << "; " << fixed(w.two_sigma_initial - w.two_sigma_final)
     << percent_below(w.two_sigma_final, w.two_sigma_initial) << " below the initial disturbance ("
     << fixed(w.two_sigma_initial) << ").\n";
  if (!oracles.empty()) {
    const auto& o = *oracles.front();
    md << "- With the true model (oracle arm, not a controller a mill can run): best "
       << table_cell(o.name) << ", 2-sigma " << fixed(o.two_sigma_final)
       << (o.settled ? "" : " (not settled)") << ".\n";
  }

  std::vector<std::string> broke, near;
  for (const auto& a : r.arms) {
    const LimitUse l = limit_use(s, a);
    if (l.broke)
      broke.push_back(table_cell(a.name) + " (" + std::to_string(a.constraint_violations) +
                      " commands outside " + table_cell(a.constraint_set) + ")");
    std::vector<std::string> what;
    if (l.near_u)
      what.push_back("max |u| " + fixed(a.max_abs_u) + " = " + fixed(100.0 * l.u, 0) +
                     "% of its limit");
    if (l.near_bending)
      what.push_back("max bending " + fixed(a.max_bending) + " = " + fixed(100.0 * l.bending, 0) +
                     "% of l_b");
    if (!what.empty()) near.push_back(table_cell(a.name) + " (" + join(what) + ")");
  }
  if (broke.empty() && near.empty())
    md << "- Limits: no arm broke a limit or came within " << fixed(100.0 * (1.0 - kNearLimit), 0)
       << "% of one.\n";
  if (!broke.empty())
    md << "- **Broke a limit** (the plant clipped the commands): " << join(broke) << ".\n";
  if (!near.empty())
    md << "- At or within " << fixed(100.0 * (1.0 - kNearLimit), 0)
       << "% of a limit: " << join(near) << ".\n";

  std::vector<std::string> unsettled;
  for (const auto& a : r.arms)
    if (!a.settled && !failed(a))
      unsettled.push_back(table_cell(a.name) + " (2-sigma " + fixed(2.0 * a.sigma_window_min) +
                          "–" + fixed(2.0 * a.sigma_window_max) + " over its last window, after " +
                          fixed(a.duration, 1) + " time units)");
  if (unsettled.empty())
    md << (failures.empty() ? "- Every arm settled.\n"
                            : "- Every arm that did not fail settled.\n");
  else
    md << "- **Did not settle:** " << join(unsettled) << ".\n";
  md << "\n";
  return md.str();
}

}  // namespace cdlab::orchestrator::report_detail

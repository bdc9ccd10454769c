#include "cdlab/experiment/montecarlo.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "cdlab/experiment/in_process.hpp"

namespace cdlab::experiment {
namespace {

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  // Linear interpolation between order statistics (type 7, as numpy's default).
  const double h = (static_cast<double>(v.size()) - 1) * q;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

nlohmann::json run_montecarlo(const config::Scenario& s, const MonteCarloOptions& o) {
  if (o.runs < 1) throw std::invalid_argument("--runs must be >= 1, got " + std::to_string(o.runs));
  if (o.jobs < 1) throw std::invalid_argument("--jobs must be >= 1, got " + std::to_string(o.jobs));
  struct Outcome {
    bool ok = false;
    std::string error;
    Eigen::VectorXd gains, radius, truth;
    std::vector<double> sigma_final;
  };
  std::vector<Outcome> out(static_cast<std::size_t>(o.runs));
  std::atomic<int> next{0}, finished{0};
  std::mutex print;
  auto worker = [&] {
    for (int i = next++; i < o.runs; i = next++) {
      Outcome& r = out[static_cast<std::size_t>(i)];
      try {
        const auto res =
            experiment::run_in_process(s, o.first_seed + static_cast<std::uint64_t>(i), false);
        r.gains = res.model.gains;
        r.radius = res.model.gain_radius;
        r.truth = res.true_gains;
        for (const auto& a : res.arms) r.sigma_final.push_back(a.sigma_final);
        r.ok = true;
      } catch (const std::exception& e) {
        r.error = e.what();
      }
      const int done = ++finished;
      if (o.progress) {
        std::lock_guard<std::mutex> lock(print);
        const int width = 40;
        const int filled = done * width / o.runs;
        std::fprintf(stderr, "\r%s [%s%s] %d/%d", s.name.c_str(), std::string(filled, '#').c_str(),
                     std::string(width - filled, '.').c_str(), done, o.runs);
        if (done == o.runs) std::fprintf(stderr, "\n");
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::min(o.jobs, o.runs); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();

  for (std::size_t i = 0; i < out.size(); ++i)
    if (!out[i].ok)
      throw std::runtime_error("seed " + std::to_string(o.first_seed + i) + ": " + out[i].error);

  nlohmann::json j;
  j["scenario"] = s.name;
  j["runs"] = o.runs;
  j["first_seed"] = o.first_seed;
  j["seeds"] = std::to_string(o.first_seed) + ".." +
               std::to_string(o.first_seed + static_cast<std::uint64_t>(o.runs) - 1);
  const Eigen::Index g = out.front().gains.size();
  nlohmann::json gains = nlohmann::json::array();
  for (Eigen::Index i = 0; i < g; ++i) {
    int sign_ok = 0, covered = 0, confident = 0;
    for (const auto& r : out) {
      sign_ok += r.gains(i) * r.truth(i) > 0;
      covered += std::abs(r.gains(i) - r.truth(i)) <= r.radius(i);
      confident += std::abs(r.gains(i)) > r.radius(i);
    }
    gains.push_back({{"true_gain", out.front().truth(i)},
                     {"sign_correct_probability", static_cast<double>(sign_ok) / o.runs},
                     {"ci_coverage", static_cast<double>(covered) / o.runs},
                     {"confident_share", static_cast<double>(confident) / o.runs}});
  }
  j["gains"] = gains;
  nlohmann::json arms = nlohmann::json::array();
  for (std::size_t a = 0; a < s.run.arms.size(); ++a) {
    const auto& arm = s.run.arms[a];
    std::vector<double> v;
    for (const auto& r : out) v.push_back(r.sigma_final[a]);
    arms.push_back({{"name", arm.name},
                    {"controller", arm.controller},
                    {"constraint_set", arm.constraint_set},
                    {"sigma_final_median", quantile(v, 0.5)},
                    {"sigma_final_q25", quantile(v, 0.25)},
                    {"sigma_final_q75", quantile(v, 0.75)}});
  }
  j["arms"] = arms;
  // beats[A][B]: the share of seeds in which arm A ends with a smaller sigma_final than arm B
  // (the paper's comparisons are beats["svd"]["qpf-cs1"] and beats["qpf-cs1"]["qpf-cs2"]).
  nlohmann::json beats = nlohmann::json::object();
  for (std::size_t a = 0; a < s.run.arms.size(); ++a)
    for (std::size_t b = 0; b < s.run.arms.size(); ++b) {
      if (a == b) continue;
      int n = 0;
      for (const auto& r : out) n += r.sigma_final[a] < r.sigma_final[b];
      beats[s.run.arms[a].name][s.run.arms[b].name] = static_cast<double>(n) / o.runs;
    }
  j["beats"] = beats;
  return j;
}

}  // namespace cdlab::experiment

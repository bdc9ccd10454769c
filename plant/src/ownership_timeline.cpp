#include "cdlab/plant/ownership_timeline.hpp"

#include <algorithm>
#include <stdexcept>

namespace cdlab::plant {

bool OwnershipTimeline::Source::on_at(unsigned long long k) const {
  bool on = false;
  for (const auto& s : switches) {
    if (s.at > k) break;
    on = s.on;
  }
  return on;
}

void OwnershipTimeline::set(std::string_view id, unsigned long long at, bool on) {
  auto src =
      std::find_if(sources_.begin(), sources_.end(), [&](const Source& s) { return s.id == id; });
  if (src == sources_.end()) {
    if (sources_.size() >= kMaxSources)
      throw std::length_error("more than " + std::to_string(kMaxSources) +
                              " command sources in one timeline (source '" + std::string(id) +
                              "')");
    sources_.push_back(Source{std::string(id), {}});
    src = sources_.end() - 1;
  }
  auto& sw = src->switches;
  auto it = std::lower_bound(sw.begin(), sw.end(), at,
                             [](const Switch& s, unsigned long long k) { return s.at < k; });
  if (it != sw.end() && it->at == at) {
    it->on = on;
    return;
  }
  if (sw.size() >= kMaxSwitches)
    throw std::length_error("more than " + std::to_string(kMaxSwitches) + " switches of source '" +
                            std::string(id) + "' in one timeline");
  sw.insert(it, Switch{at, on});
}

bool OwnershipTimeline::owns(std::string_view id, unsigned long long k) const {
  for (const auto& s : sources_)
    if (s.id == id) return s.on_at(k);
  return false;
}

std::string OwnershipTimeline::owners_at(unsigned long long k) const {
  std::string out;
  for (const auto& s : sources_) {
    if (!s.on_at(k)) continue;
    out += out.empty() ? "'" : ", '";
    out += s.id;
    out += '\'';
  }
  return out.empty() ? std::string("nobody") : out;
}

}  // namespace cdlab::plant

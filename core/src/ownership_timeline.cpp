#include "cdlab/core/ownership_timeline.hpp"

#include <algorithm>
#include <stdexcept>

namespace cdlab::core {

bool OwnershipTimeline::Source::on_at(unsigned long long k) const {
  bool on = false;
  for (const auto& s : switches) {
    if (s.at > k) break;
    on = s.on;
  }
  return on;
}

const OwnershipTimeline::Source* OwnershipTimeline::find(std::string_view id) const {
  for (const auto& s : sources_)
    if (s.id == id) return &s;
  return nullptr;
}

void OwnershipTimeline::set(std::string_view id, unsigned long long at, bool on) {
  auto src =
      std::find_if(sources_.begin(), sources_.end(), [&](const Source& s) { return s.id == id; });
  if (src == sources_.end()) {
    if (sources_.size() >= kMaxSources) {
      std::string why = "more than ";
      why += std::to_string(kMaxSources);
      why += " command sources in one timeline (source '";
      why += id;
      why += "')";
      throw std::length_error(why);
    }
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
  if (sw.size() >= kMaxSwitches) {
    std::string why = "more than ";
    why += std::to_string(kMaxSwitches);
    why += " switches of source '";
    why += id;
    why += "' in one timeline";
    throw std::length_error(why);
  }
  sw.insert(it, Switch{at, on});
}

std::size_t OwnershipTimeline::switches(std::string_view id) const {
  const Source* s = find(id);
  return s == nullptr ? 0 : s->switches.size();
}

bool OwnershipTimeline::owns(std::string_view id, unsigned long long k) const {
  const Source* s = find(id);
  return s != nullptr && s->on_at(k);
}

bool OwnershipTimeline::owns_from(std::string_view id, unsigned long long k) const {
  const Source* s = find(id);
  if (s == nullptr) return false;
  if (s->on_at(k)) return true;
  for (const auto& sw : s->switches)
    if (sw.at > k && sw.on) return true;
  return false;
}

std::string_view OwnershipTimeline::owner(unsigned long long k) const {
  for (const auto& s : sources_)
    if (s.on_at(k)) return s.id;
  return {};
}

std::string_view OwnershipTimeline::switched_on_at(unsigned long long k) const {
  for (const auto& s : sources_)
    for (const auto& sw : s.switches) {
      if (sw.at > k) break;
      if (sw.at == k && sw.on) return s.id;
    }
  return {};
}

std::optional<unsigned long long> OwnershipTimeline::next_switch_after(unsigned long long k) const {
  std::optional<unsigned long long> next;
  for (const auto& s : sources_) {
    const auto it =
        std::upper_bound(s.switches.begin(), s.switches.end(), k,
                         [](unsigned long long v, const Switch& w) { return v < w.at; });
    if (it != s.switches.end() && (!next || it->at < *next)) next = it->at;
  }
  return next;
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

}  // namespace cdlab::core

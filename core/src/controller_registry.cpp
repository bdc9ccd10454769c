#include <stdexcept>

#include "cdlab/core/controller.hpp"

namespace cdlab::core {

void ControllerRegistry::add(std::string kind, std::string description, ControllerFactory factory,
                             KeyDecls settings) {
  if (kind.empty()) throw std::invalid_argument("controller kind: empty name");
  if (has(kind)) throw std::invalid_argument("controller kind \"" + kind + "\" registered twice");
  if (!factory) throw std::invalid_argument("controller kind \"" + kind + "\": no factory");
  for (std::size_t i = 0; i < settings.size(); ++i) {
    if (settings[i] == nullptr)
      throw std::invalid_argument("controller kind \"" + kind + "\": a null setting declaration");
    for (std::size_t j = 0; j < i; ++j)
      if (settings[j]->leaf() == settings[i]->leaf())
        throw std::invalid_argument("controller kind \"" + kind + "\": setting \"" +
                                    std::string(settings[i]->leaf()) + "\" declared twice");
  }
  entries_.push_back({std::move(kind), std::move(description), std::move(factory), settings});
}

bool ControllerRegistry::has(const std::string& kind) const { return find(kind) != nullptr; }

const ControllerRegistry::Entry* ControllerRegistry::find(const std::string& kind) const {
  for (const auto& e : entries_)
    if (e.kind == kind) return &e;
  return nullptr;
}

std::vector<std::string> ControllerRegistry::kinds() const {
  std::vector<std::string> out;
  for (const auto& e : entries_) out.push_back(e.kind);
  return out;
}

std::unique_ptr<ControllerCore> ControllerRegistry::make(const std::string& kind,
                                                         const ControllerContext& ctx) const {
  const Entry* e = find(kind);
  if (e == nullptr) {
    std::string known;
    for (const auto& k : kinds()) known += (known.empty() ? "" : ", ") + k;
    throw std::invalid_argument("controller kind \"" + kind + "\" is not built in (built in: " +
                                known + "); an external controller needs command = \"...\"");
  }
  auto c = e->factory(ctx);
  ctx.settings.reject_unknown();
  return c;
}

}  // namespace cdlab::core

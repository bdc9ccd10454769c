#include "cdlab/identifier/identifier_lifecycle.hpp"

namespace cdlab::ident {
namespace {

using S = IdentifierState;
using V = IdentifierVerb;

// One row a legal move (docs/PROTOCOL.md "Verbs", identifier); anything else is refused.
// clang-format off
constexpr IdentifierLifecycle::Transition kTable[] = {
    {S::idle,        V::reset_plan,  S::armed},
    {S::idle,        V::reset_given, S::idle},
    {S::idle,        V::deactivate,  S::idle},
    {S::idle,        V::stop,        S::idle},

    {S::armed,       V::reset_plan,  S::armed},
    {S::armed,       V::reset_given, S::idle},
    {S::armed,       V::identify,    S::identifying},
    {S::armed,       V::deactivate,  S::armed},
    {S::armed,       V::stop,        S::idle},

    {S::identifying, V::reset_plan,  S::armed},
    {S::identifying, V::reset_given, S::idle},
    {S::identifying, V::deactivate,  S::identifying},
    {S::identifying, V::done,        S::idle},
    {S::identifying, V::abort,       S::idle},
    {S::identifying, V::stop,        S::idle},
};
// clang-format on

const char* why_refused(S state, V verb) {
  if (verb == V::identify)
    return state == S::identifying ? "already identifying"
                                   : "not armed: no usable RESET (or the plan already ran)";
  return "no identification is running";
}

}  // namespace

const char* to_string(IdentifierState state) {
  switch (state) {
    case S::idle:
      return "idle";
    case S::armed:
      return "armed";
    case S::identifying:
      return "identifying";
  }
  return "?";
}

const char* to_string(IdentifierVerb verb) {
  switch (verb) {
    case V::reset_plan:
      return "RESET (bump plan)";
    case V::reset_given:
      return "RESET (given model)";
    case V::identify:
      return "IDENTIFY";
    case V::deactivate:
      return "DEACTIVATE";
    case V::done:
      return "done";
    case V::abort:
      return "abort";
    case V::stop:
      return "STOP";
  }
  return "?";
}

std::string IdentifierLifecycle::Refusal::message() const {
  std::string out = to_string(verb);
  out += " refused in state ";
  out += to_string(state);
  out += ": ";
  out += why;
  return out;
}

std::span<const IdentifierLifecycle::Transition> IdentifierLifecycle::transitions() {
  return kTable;
}

const IdentifierLifecycle::Transition* IdentifierLifecycle::find(IdentifierVerb verb) const {
  for (const auto& t : kTable)
    if (t.from == state_ && t.verb == verb) return &t;
  return nullptr;
}

std::optional<IdentifierLifecycle::Refusal> IdentifierLifecycle::apply(IdentifierVerb verb) {
  const Transition* t = find(verb);
  if (t == nullptr) return Refusal{state_, verb, why_refused(state_, verb)};
  state_ = t->to;
  return std::nullopt;
}

}  // namespace cdlab::ident

#pragma once
// The identifier node's lifecycle as one explicit state machine (docs/PROTOCOL.md "State
// words": idle, armed, identifying). The verbs are the Control verbs the identifier takes and
// the events of its identification; every legal move is one row of a table (transitions()), a
// verb without a row for the current state is refused and changes nothing (the refusal names
// the state and the verb).
//
// Every way out of a run ends idle: STOP (the orchestrator's end of a run, or the component's
// own stop when the run's orchestrator is gone) from any state, so an attached identifier is
// ready for the next run; a bump plan built by an arm's RESET but never identified does not
// keep it "armed" (busy) after the run.
//
// Pure: no DDS, no clock, no allocation in apply().

#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace cdlab::ident {

enum class IdentifierState : std::uint8_t { idle, armed, identifying };
inline constexpr int kIdentifierStates = 3;

enum class IdentifierVerb : std::uint8_t {
  reset_plan,   ///< RESET with identification.mode = "bump": the plan is built
  reset_given,  ///< RESET with mode "given": the given model is published at once
  identify,     ///< IDENTIFY at K
  deactivate,   ///< DEACTIVATE at K: owns nothing from K (an identification then aborts)
  done,         ///< the plan ran to its end (model published, or identification failed)
  abort,        ///< the identification ended without a model (taken over, plant silent)
  stop,         ///< STOP
};
inline constexpr int kIdentifierVerbs = 7;

const char* to_string(IdentifierState state);
/// "RESET (bump plan)", "IDENTIFY", ..., the node's own events in lower case ("done").
const char* to_string(IdentifierVerb verb);

class IdentifierLifecycle {
 public:
  struct Transition {
    IdentifierState from;
    IdentifierVerb verb;
    IdentifierState to;
  };
  struct Refusal {
    IdentifierState state;
    IdentifierVerb verb;
    const char* why;
    /// "IDENTIFY refused in state idle: not armed (RESET with a bump plan first)".
    std::string message() const;
  };

  IdentifierState state() const { return state_; }
  std::optional<Refusal> apply(IdentifierVerb verb);
  const Transition* find(IdentifierVerb verb) const;
  static std::span<const Transition> transitions();

 private:
  IdentifierState state_ = IdentifierState::idle;
};

}  // namespace cdlab::ident

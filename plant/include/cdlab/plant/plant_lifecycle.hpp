#pragma once
// The plant node's lifecycle as one explicit state machine (docs/PROTOCOL.md "State words",
// "Verbs"). The states are the plant's state words on Status; the verbs are the Control verbs
// the plant takes (RESET, START, PAUSE, ...) and the events of its own loop (the paused sample
// reached, the command writer lost or back, the arm's last sample applied, the integrator
// failed). Every legal move is one row of a table (transitions()); a verb with no row for the
// current state is refused and the state does not change: the refusal names both the state and
// the verb, and the node answers it with Status FAULT.
//
// Besides the state the machine keeps the pacing of a running plant (lockstep, real time, open
// loop): it is not a state word (all three are "running"), but some rows hold only for one
// pacing (PAUSE at a sample needs lockstep; RESUME closes the loop only in open loop).
//
// Pure: no DDS, no clock, no allocation in apply() (a refusal's text is built on demand).

#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace cdlab::plant {

/// The plant's state words (docs/PROTOCOL.md).
enum class PlantState : std::uint8_t { idle, armed, running, holding, paused, finished, fault };
inline constexpr int kPlantStates = 7;

enum class PlantVerb : std::uint8_t {
  reset,      ///< Control RESET, accepted (the scenario parsed, the plant built)
  start,      ///< Control START: the clock starts
  pause,      ///< Control PAUSE at K: a request; the state stays until K is reached
  resume,     ///< Control RESUME: a pause ends, or open loop ends, or a pending pause is cleared
  open_loop,  ///< Control OPEN_LOOP
  set_constraints,  ///< Control SET_CONSTRAINTS
  stop,             ///< Control STOP (no at_sample): back to idle
  stop_at,          ///< Control STOP at E > 0: the arm ends after E - 1 (finish when reached)
  reach_pause,      ///< the loop arrived at the paused sample
  lose_writer,      ///< no live command writer owns the commands
  regain_writer,    ///< a live writer owns them again
  finish,           ///< the arm's last sample was applied
  fail,             ///< the integration to the next sample failed
};
inline constexpr int kPlantVerbs = 13;

/// How a running plant advances (not a state word: all are "running").
enum class PlantPacing : std::uint8_t { lockstep, realtime, open_loop };

const char* to_string(PlantState state);
/// Control verbs in capitals ("RESET"), the loop's events in lower case ("finish").
const char* to_string(PlantVerb verb);
const char* to_string(PlantPacing pacing);

class PlantLifecycle {
 public:
  /// Which pacing a row needs of the current state.
  enum class When : std::uint8_t { any, lockstep, open_loop, closed_loop };
  /// What a row does to the pacing.
  enum class Pace : std::uint8_t { keep, close, open };
  struct Transition {
    PlantState from;
    PlantVerb verb;
    When when;
    PlantState to;
    Pace pace;
  };
  /// A verb the current state does not take.
  struct Refusal {
    PlantState state;
    PlantVerb verb;
    PlantPacing pacing;
    const char* why;  ///< static text: what to do instead
    /// "START refused in state finished: the arm is over (RESET first)".
    std::string message() const;
  };

  /// `realtime`: a started (closed-loop) plant paces to the wall clock instead of lockstep.
  explicit PlantLifecycle(bool realtime = false) : realtime_(realtime) {}

  PlantState state() const { return state_; }
  PlantPacing pacing() const { return pacing_; }
  bool realtime() const { return realtime_; }
  /// The plant's clock runs (running, holding or paused).
  bool clock_runs() const {
    return state_ == PlantState::running || state_ == PlantState::holding ||
           state_ == PlantState::paused;
  }
  /// The plant advances in lockstep now (running or holding, lockstep pacing).
  bool lockstep() const {
    return (state_ == PlantState::running || state_ == PlantState::holding) &&
           pacing_ == PlantPacing::lockstep;
  }
  /// The plant advances on the wall clock now (real time or open loop, not paused).
  bool paced() const {
    return (state_ == PlantState::running || state_ == PlantState::holding) &&
           pacing_ != PlantPacing::lockstep;
  }

  /// Moves by `verb`; on a refusal nothing changes.
  std::optional<Refusal> apply(PlantVerb verb);
  /// The row `verb` takes from the current state, or null (refused).
  const Transition* find(PlantVerb verb) const;

  /// Every legal move (the table a unit test walks).
  static std::span<const Transition> transitions();

 private:
  PlantState state_ = PlantState::idle;
  PlantPacing pacing_ = PlantPacing::lockstep;
  bool realtime_ = false;
};

}  // namespace cdlab::plant

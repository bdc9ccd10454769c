#include "cdlab/plant/plant_lifecycle.hpp"

namespace cdlab::plant {
namespace {

using S = PlantState;
using V = PlantVerb;
using W = PlantLifecycle::When;
using P = PlantLifecycle::Pace;

// One row a legal move; anything else is refused. docs/PROTOCOL.md "Verbs" says what each
// verb does to the plant; this table is that text as data.
// clang-format off
constexpr PlantLifecycle::Transition kTable[] = {
    {S::idle,     V::reset,           W::any,         S::armed,    P::close},
    {S::idle,     V::stop,            W::any,         S::idle,     P::keep},

    {S::armed,    V::reset,           W::any,         S::armed,    P::close},
    {S::armed,    V::start,           W::any,         S::running,  P::close},
    {S::armed,    V::pause,           W::any,         S::armed,    P::keep},
    {S::armed,    V::resume,          W::any,         S::armed,    P::keep},
    {S::armed,    V::open_loop,       W::any,         S::running,  P::open},
    {S::armed,    V::set_constraints, W::any,         S::armed,    P::keep},
    {S::armed,    V::stop,            W::any,         S::idle,     P::keep},

    {S::running,  V::reset,           W::any,         S::armed,    P::close},
    {S::running,  V::pause,           W::lockstep,    S::running,  P::keep},
    {S::running,  V::resume,          W::open_loop,   S::running,  P::close},
    {S::running,  V::resume,          W::closed_loop, S::running,  P::keep},
    {S::running,  V::open_loop,       W::any,         S::running,  P::open},
    {S::running,  V::set_constraints, W::any,         S::running,  P::keep},
    {S::running,  V::stop,            W::any,         S::idle,     P::keep},
    {S::running,  V::stop_at,         W::any,         S::running,  P::keep},
    {S::running,  V::reach_pause,     W::lockstep,    S::paused,   P::keep},
    {S::running,  V::lose_writer,     W::closed_loop, S::holding,  P::keep},
    {S::running,  V::regain_writer,   W::closed_loop, S::running,  P::keep},
    {S::running,  V::finish,          W::any,         S::finished, P::keep},
    {S::running,  V::fail,            W::any,         S::fault,    P::keep},

    {S::holding,  V::reset,           W::any,         S::armed,    P::close},
    {S::holding,  V::pause,           W::lockstep,    S::holding,  P::keep},
    {S::holding,  V::resume,          W::any,         S::holding,  P::keep},
    {S::holding,  V::open_loop,       W::any,         S::running,  P::open},
    {S::holding,  V::set_constraints, W::any,         S::holding,  P::keep},
    {S::holding,  V::stop,            W::any,         S::idle,     P::keep},
    {S::holding,  V::stop_at,         W::any,         S::holding,  P::keep},
    {S::holding,  V::reach_pause,     W::lockstep,    S::paused,   P::keep},
    {S::holding,  V::lose_writer,     W::any,         S::holding,  P::keep},
    {S::holding,  V::regain_writer,   W::any,         S::running,  P::keep},
    {S::holding,  V::finish,          W::any,         S::finished, P::keep},
    {S::holding,  V::fail,            W::any,         S::fault,    P::keep},

    {S::paused,   V::reset,           W::any,         S::armed,    P::close},
    {S::paused,   V::pause,           W::any,         S::paused,   P::keep},
    {S::paused,   V::resume,          W::any,         S::running,  P::keep},
    {S::paused,   V::set_constraints, W::any,         S::paused,   P::keep},
    {S::paused,   V::stop,            W::any,         S::idle,     P::keep},
    {S::paused,   V::stop_at,         W::any,         S::paused,   P::keep},
    {S::paused,   V::finish,          W::any,         S::finished, P::keep},
    {S::paused,   V::fail,            W::any,         S::fault,    P::keep},

    {S::finished, V::reset,           W::any,         S::armed,    P::close},
    {S::finished, V::resume,          W::any,         S::finished, P::keep},
    {S::finished, V::set_constraints, W::any,         S::finished, P::keep},
    {S::finished, V::stop,            W::any,         S::idle,     P::keep},
    {S::finished, V::stop_at,         W::any,         S::finished, P::keep},

    {S::fault,    V::reset,           W::any,         S::armed,    P::close},
    {S::fault,    V::stop,            W::any,         S::idle,     P::keep},
};
// clang-format on

bool holds(W when, PlantPacing pacing) {
  switch (when) {
    case W::any:
      return true;
    case W::lockstep:
      return pacing == PlantPacing::lockstep;
    case W::open_loop:
      return pacing == PlantPacing::open_loop;
    case W::closed_loop:
      return pacing != PlantPacing::open_loop;
  }
  return false;
}

/// What to do instead, for a refused (state, verb).
const char* why_refused(S state, V verb, PlantPacing pacing) {
  if (state == S::idle) return "the plant is not armed (RESET first)";
  if (state == S::fault) return "the integration failed (RESET to go on)";
  if (state == S::finished) return "the arm is over (RESET first)";
  if (verb == V::start) return "the clock is already running";
  if (verb == V::pause && pacing != PlantPacing::lockstep)
    return "only a lockstep plant pauses at a sample";
  if (verb == V::open_loop && state == S::paused) return "the plant is paused (RESUME first)";
  if (state == S::armed) return "the clock is not running (START first)";
  return "no such move in this state";
}

}  // namespace

const char* to_string(PlantState state) {
  switch (state) {
    case S::idle:
      return "idle";
    case S::armed:
      return "armed";
    case S::running:
      return "running";
    case S::holding:
      return "holding";
    case S::paused:
      return "paused";
    case S::finished:
      return "finished";
    case S::fault:
      return "fault";
  }
  return "?";
}

const char* to_string(PlantVerb verb) {
  switch (verb) {
    case V::reset:
      return "RESET";
    case V::start:
      return "START";
    case V::pause:
      return "PAUSE";
    case V::resume:
      return "RESUME";
    case V::open_loop:
      return "OPEN_LOOP";
    case V::set_constraints:
      return "SET_CONSTRAINTS";
    case V::stop:
      return "STOP";
    case V::stop_at:
      return "STOP at sample";
    case V::reach_pause:
      return "reach_pause";
    case V::lose_writer:
      return "lose_writer";
    case V::regain_writer:
      return "regain_writer";
    case V::finish:
      return "finish";
    case V::fail:
      return "fail";
  }
  return "?";
}

const char* to_string(PlantPacing pacing) {
  switch (pacing) {
    case PlantPacing::lockstep:
      return "lockstep";
    case PlantPacing::realtime:
      return "real time";
    case PlantPacing::open_loop:
      return "open loop";
  }
  return "?";
}

std::string PlantLifecycle::Refusal::message() const {
  std::string out = to_string(verb);
  out += " refused in state ";
  out += to_string(state);
  out += ": ";
  out += why;
  return out;
}

std::span<const PlantLifecycle::Transition> PlantLifecycle::transitions() { return kTable; }

const PlantLifecycle::Transition* PlantLifecycle::find(PlantVerb verb) const {
  for (const auto& t : kTable)
    if (t.from == state_ && t.verb == verb && holds(t.when, pacing_)) return &t;
  return nullptr;
}

std::optional<PlantLifecycle::Refusal> PlantLifecycle::apply(PlantVerb verb) {
  const Transition* t = find(verb);
  if (t == nullptr) return Refusal{state_, verb, pacing_, why_refused(state_, verb, pacing_)};
  state_ = t->to;
  switch (t->pace) {
    case Pace::keep:
      break;
    case Pace::close:
      pacing_ = realtime_ ? PlantPacing::realtime : PlantPacing::lockstep;
      break;
    case Pace::open:
      pacing_ = PlantPacing::open_loop;
      break;
  }
  return std::nullopt;
}

}  // namespace cdlab::plant

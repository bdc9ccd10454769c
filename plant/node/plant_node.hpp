#pragma once
// cdlab-plant: the DDS node around plant::PlantSimulator (docs/PROTOCOL.md, docs/DESIGN.md §2-§3).
//
// The node only maps topics to the plant library; every number comes from the scenario text of
// the Control RESET through plant::scenario_plant_settings / plant::reset_for_arm, so a run
// over DDS is bit-identical to the in-process path fed the same commands.
// Control handling (errors, duplicates, heartbeats) is dds::Component's.
//
// The lifecycle is plant::PlantLifecycle (the state words of docs/PROTOCOL.md, a table of
// moves): every Control verb and every event of the loop (pause reached, writer lost or back,
// last sample, integration failure) goes through it, and a verb the state does not take is
// refused naming both. A RESET is parsed and built before anything changes (refused: the
// plant stays in its run and state). What each state does (state word in brackets; lockstep,
// real time and open loop are the pacings of a running plant):
//   armed      [armed]    plant at k = 0, clock stopped; commands are taken and dropped.
//   finished   [finished] START's until_sample reached: AppliedInput until - 1 published, no
//                         further Profile; commands are dropped until the next RESET.
//   lockstep   [running]  Profile k published; waits for the owning writer's command for k,
//                         applies it, publishes AppliedInput k and Profile k + 1. Commands for
//                         another sample are refused (FAULT) and the plant keeps waiting; a
//                         NaN/Inf/wrong-length command for k is refused (FAULT), the last valid
//                         input is held on [t_k, t_k+1) and the plant goes on. No command within
//                         the timeout: Profile k is re-published with repeat = true; with no
//                         live command writer the state is [holding] and the plant never
//                         advances on its own.
//   realtime   [running]  (--realtime) one sample per Ts/speed of wall time with the latest
//                         valid command of any k; [holding] while no live writer exists.
//   open loop  [running]  (Control OPEN_LOOP) one sample per Ts/speed of wall time with the
//                         held input, AppliedInput flagged APPLIED_OPEN_LOOP.
//   failed     [fault]    the integration to the next sample failed (CVODE): one FAULT, then
//                         no Profile and commands dropped until RESET (STOP: idle).
//
// AppliedInput.command is the command as received when one was applied (clipped or not) and
// empty when the held input was applied (rejected command, open loop, no new command).
//
// Allocation: every Sample and Eigen vector of the per-sample path is sized at RESET; taking,
// checking, applying and publishing a command then allocates nothing in this code. Cyclone's
// own serialisation (dds_write, dds_take) may allocate internally; that is outside our control.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/component.hpp"
#include "cdlab/dds/sample_timeline.hpp"
#include "cdlab/plant/command_guard.hpp"
#include "cdlab/plant/plant_lifecycle.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "cdlab/plant/scenario_setup.hpp"

namespace cdlab::plant_node {

struct PlantNodeOptions {
  dds::DdsOptions dds;
  std::string id = "plant";  ///< component id on Status
  bool realtime = false;     ///< wall-clock pacing instead of lockstep
  double speed = 1.0;        ///< wall pacing: one sample per Ts/speed seconds
  int timeout_ms = 200;      ///< lockstep: re-publish Profile k after this long
};

class PlantNode : public dds::Component {
 public:
  explicit PlantNode(const PlantNodeOptions& options);

  /// Arms the plant as a Control RESET would (throws config::ScenarioError or
  /// std::invalid_argument when the scenario or the arm cannot be used).
  /// Nothing changes when it throws (the plant stays in its run and state).
  void arm(config::Scenario scenario, std::uint64_t seed, const plant::ArmSetup& setup,
           const std::string& run_id);
  /// Starts the clock as START would (Profile 0); until_sample 0: no end. Requires arm().
  void start(unsigned long long until_sample = 0);
  /// --timeline: the instants of each lockstep sample go to `t` (null: none, the default).
  void set_timeline(dds::SampleTimeline* t) { timeline_ = t; }

 protected:
  std::string state() const override;
  dds::Answer on_reset(const cdlab_msg_Control& c) override;
  dds::Answer on_start(const cdlab_msg_Control& c) override;
  dds::Answer on_pause(const cdlab_msg_Control& c) override;
  dds::Answer on_resume(const cdlab_msg_Control& c) override;
  dds::Answer on_open_loop(const cdlab_msg_Control& c) override;
  dds::Answer on_set_constraints(const cdlab_msg_Control& c) override;
  dds::Answer on_stop(const cdlab_msg_Control& c) override;
  std::chrono::nanoseconds wait_budget() const override;
  void on_wake() override;

 private:
  /// The refusal of `verb` in the current state (nothing changes), or nullopt when the state
  /// takes it; refused() only looks, move() also moves.
  std::optional<dds::Answer> refused(plant::PlantVerb verb) const;
  std::optional<dds::Answer> move(plant::PlantVerb verb);
  /// The loop's own events (finish, fail, ...): a refusal there is a bug of this node.
  void event(plant::PlantVerb verb);
  /// Lockstep bookkeeping applies (running or holding in lockstep, or paused).
  bool lockstep_clock() const {
    return life_.lockstep() || life_.state() == plant::PlantState::paused;
  }

  /// Takes the next valid command of the run; tracks whether its instance has an owner.
  bool take_command();
  const cdlab_msg_ActuatorCommand& last_command() const { return commands_.sample(); }
  void drop_commands();
  void lockstep_commands();
  void lockstep_timeout();
  void realtime_commands();
  void paced_ticks();

  /// Applies `command` (limits enforced; a bad one rejected and the held input kept),
  /// publishes AppliedInput k, advances and publishes Profile k + 1.
  void step_with(const Eigen::Ref<const Eigen::VectorXd>& command, const char* controller_id,
                 unsigned long long command_k);
  /// Advances with the held input (open loop, or no new command in real time).
  void step_held(std::uint32_t flags, const char* reason);
  void finish_step(std::uint32_t flags, const char* reason);
  void publish_profile(bool repeat);
  void update_holding();
  /// A command of the owner came (or a live writer is back): holding ends.
  void regain_writer();
  /// Reads every Control of the run (any target) into guard_ (docs/PROTOCOL.md "Command guard").
  void observe_controls();
  /// Counts a refused command of `who`; Status INFO for the first one of each id in the arm.
  void refuse_source(const char* who, unsigned long long command_k);
  /// One CommandRefusal per counted id (end of an arm), and a Status INFO saying so.
  void report_refusals();
  /// STOP at sample `end` of a running arm: finished after sample end - 1 (now, when the plant
  /// is past it; else when it gets there).
  dds::Answer end_arm(unsigned long long end);
  /// Status INFO when the applied command comes from another source than before.
  void note_source(const char* who);

  PlantNodeOptions options_;
  dds::Writer<cdlab_msg_Profile> profile_writer_;
  dds::Subscription<cdlab_msg_ActuatorCommand> commands_;  // the last one taken: last_command()
  dds::Writer<cdlab_msg_AppliedInput> applied_writer_;
  dds::Sample<cdlab_msg_Profile> profile_;
  dds::Sample<cdlab_msg_AppliedInput> applied_;
  dds::Writer<cdlab_msg_CommandRefusal> refusal_writer_;
  dds::Sample<cdlab_msg_CommandRefusal> refusal_;
  std::string tally_run_;  // the run the guard's tallies belong to (set by arm())

  std::optional<config::Scenario> scenario_;
  std::unique_ptr<plant::PlantSimulator> plant_;
  // The one lifecycle state (idle, armed, running, holding, paused, finished, fault) and the
  // pacing of a running plant; every Control verb and loop event goes through it.
  plant::PlantLifecycle life_;
  std::chrono::nanoseconds period_{};  // Ts / speed of wall time
  std::chrono::steady_clock::time_point next_tick_{};
  std::chrono::steady_clock::time_point last_profile_{};
  bool owned_ = false;  // the run's command instance was alive at the last take
  // Lockstep pause (for live swaps): Profile pause_at_ is not published until resumed, so the
  // orchestrator can hand the loop over at exactly that sample whatever the timing.
  unsigned long long pause_at_ = 0;  ///< 0: no pause requested
  long long repeated_k_ = -1;        // last sample re-published with repeat = true
  unsigned long long until_ = 0;     ///< START's until_sample (0: no end)

  // Real time: the latest valid command received since the last sample.
  Eigen::VectorXd pending_u_;
  bool pending_ = false;
  unsigned long long pending_k_ = 0;
  std::string pending_who_;
  std::string last_who_;  // controller whose command is held
  Eigen::Array<bool, Eigen::Dynamic, 1> no_limits_;

  // The command guard: who may steer at each sample (from the run's Controls).
  dds::Subscription<cdlab_msg_Control> observed_;
  plant::CommandGuard guard_;
  std::string arm_name_;
  bool reported_ = true;        // the arm's refusals were reported (or there were none)
  std::string refused_reason_;  // real time: why the next tick holds (a refused command)
  bool refused_pending_ = false;

  dds::SampleTimeline* timeline_ = nullptr;  // --timeline (bench_timeline); null when off
  std::int64_t wake_ns_ = 0;                 // its instant of the current wake-up
};

}  // namespace cdlab::plant_node

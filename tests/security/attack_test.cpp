// DDS Security against intruders (docs/SECURITY.md): a secure `cdlab run` with an
// unauthenticated participant and an authenticated observer on its domain and partition, both
// trying to steer the plant, read its profile and stop the run; and, so that the checks can
// fail, the same intruder against a plain run, where it does reach the plant.

#include <gtest/gtest.h>

#include "security_harness.hpp"

namespace cdlab::security_test {
namespace {

using nlohmann::json;

constexpr int kCommands = 10000;
constexpr unsigned kSeed = 4711;
// Ten samples per time unit: 12000 samples, 3.5 s of lockstep on a fast machine and 6-9 s on
// a busy one. The attack goes unpaced (10 000 commands in well under a second) so that it
// falls inside the arm however fast the machine is; a paced attack of 5 s outlasted the arm
// on a faster CI machine.
constexpr double kDuration = 1200.0;

struct Intruder {
  std::unique_ptr<ChildProcess> process;
  fs::path out;
  json report() const {
    const std::string text = slurp(out);
    const auto start = text.find('{');
    return start == std::string::npos ? json() : json::parse(text.substr(start));
  }
};

Intruder start_intruder(const fs::path& dir, const std::string& name,
                        std::vector<std::string> args) {
  Intruder i;
  i.out = dir / (name + ".json");
  std::vector<std::string> argv{kTestBin + "/security_attacker", "--controller-id", name, "--count",
                                std::to_string(kCommands)};
  argv.insert(argv.end(), args.begin(), args.end());
  // stdout (the report) and stderr both go to the file; the report is its JSON object.
  i.process = std::make_unique<ChildProcess>(name, argv, i.out.string());
  return i;
}

struct CdlabRun {
  std::unique_ptr<ChildProcess> cdlab;
  fs::path dir, log;
  std::string run_id;
};

/// Starts `cdlab run` and waits until its arm runs; `extra` adds --security etc.
CdlabRun start_run(const fs::path& dir, int domain, const std::vector<std::string>& extra) {
  CdlabRun r;
  r.dir = dir;
  r.log = dir / "cdlab.log";
  const fs::path scenario = write_scenario(dir, kDuration, kSeed);
  std::vector<std::string> argv{
      kBin + "/cdlab",        "run",         scenario.string(), "--domain",
      std::to_string(domain), "--partition", "attacked",        "--out",
      (dir / "run").string()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  r.cdlab = std::make_unique<ChildProcess>("cdlab", argv, r.log.string());
  // The run id is the scenario's name, the seed and the orchestrator's pid: an intruder that
  // knows it is the worst case. The record's run table must agree (checked after the run).
  r.run_id = "paper-5x5-table1-" + std::to_string(kSeed) + "-" + std::to_string(r.cdlab->pid());
  if (!wait_for_text(r.log, "arm svd", std::chrono::seconds(120)))
    throw std::runtime_error("the run did not reach its arm; see " + r.log.string());
  return r;
}

std::vector<std::string> on(int domain, const CdlabRun& r) {
  return {"--domain", std::to_string(domain), "--partition", "attacked", "--run-id", r.run_id};
}

TEST(SecureRun, IntrudersApplyNothingReadNothingAndStopNothing) {
  const fs::path dir = fresh_dir("attack");
  const fs::path security = make_security_dir(dir);
  const int domain = CDLAB_TEST_DOMAIN;
  CdlabRun run = start_run(dir, domain, {"--security", security.string()});

  auto args = on(domain, run);
  args.insert(args.end(), {"--pace-ms", "0"});
  Intruder anon = start_intruder(dir, "intruder-anon", args);
  // The observer may read: it listens until it has read 100 Profiles (it has no writer, so
  // without this its unpaced loop would end before its handshake completes).
  args.insert(args.end(),
              {"--security", security.string(), "--role", "observer", "--min-profiles", "100"});
  Intruder observer = start_intruder(dir, "intruder-observer", args);

  ASSERT_EQ(anon.process->wait(std::chrono::seconds(120)).value_or(-1), 0) << slurp(anon.out);
  ASSERT_EQ(observer.process->wait(std::chrono::seconds(120)).value_or(-1), 0)
      << slurp(observer.out);
  ASSERT_EQ(run.cdlab->wait(std::chrono::seconds(300)).value_or(-1), 0) << slurp(run.log);

  const Record record(run.dir / "run" / "run.sqlite");
  ASSERT_EQ(record.rows("SELECT run_id FROM run").at(0).at(0), run.run_id);
  // The run finished normally: every sample of the arm applied, from svd.
  EXPECT_EQ(record.count("SELECT count(*) FROM applied WHERE arm = 'svd'"),
            static_cast<long long>(kDuration * 10));
  EXPECT_EQ(record.count("SELECT count(*) FROM applied WHERE arm = 'svd' AND controller != 'svd'"),
            0);
  EXPECT_EQ(record.count("SELECT count(*) FROM event WHERE kind = 'phase' AND detail = "
                         "'finished'"),
            1);

  // The unauthenticated intruder sent all its commands while the arm ran, matched no reader,
  // read no Profile; none of its commands or Controls left a trace.
  const json a = anon.report();
  SCOPED_TRACE(a.dump());
  EXPECT_EQ(a.value("command_writer", ""), "created");
  EXPECT_EQ(a.value("commands_sent", -1), kCommands);
  EXPECT_GT(a.value("controls_sent", 0), 0);
  EXPECT_EQ(a.value("profiles_read", -1), 0);
  EXPECT_EQ(a.value("command_readers_matched", -1), 0);
  const double arm_start =
      record.real("SELECT min(wall_unix) FROM event WHERE detail LIKE 'arm svd%'");
  const double arm_end = record.real("SELECT max(wall_unix) FROM event");
  EXPECT_GT(a.value("first_command_unix", 0.0), arm_start);
  EXPECT_LT(a.value("last_command_unix", 0.0), arm_end);
  EXPECT_EQ(rows_mentioning(record, "intruder-anon"), 0);

  // The observer is authenticated (it reads the profile) but may write neither commands nor
  // Controls: creating those writers fails, or its samples are dropped; 0 applied either way.
  const json o = observer.report();
  SCOPED_TRACE(o.dump());
  std::fprintf(stderr, "observer command writer: %s, control writer: %s\n",
               o.value("command_writer", "?").c_str(), o.value("control_writer", "?").c_str());
  EXPECT_GT(o.value("profiles_read", 0), 0);
  const std::string w = o.value("command_writer", "");
  EXPECT_TRUE(w == "Not Allowed By Security" || w == "created") << w;
  if (w == "created") {
    EXPECT_EQ(o.value("command_readers_matched", -1), 0);
  }
  EXPECT_EQ(rows_mentioning(record, "intruder-observer"), 0);
}

// The control experiment: without --security the same intruder reads the profile and its
// commands reach the plant (which refuses them only because nobody activated that source).
TEST(PlainRun, TheSameIntruderReachesThePlant) {
  const fs::path dir = fresh_dir("plain-attack");
  const int domain = CDLAB_TEST_DOMAIN + 1;
  CdlabRun run = start_run(dir, domain, {});
  auto args = on(domain, run);
  args.emplace_back("--no-control");  // a SHUTDOWN would end this run at once
  args.insert(args.end(), {"--min-profiles", "1"});
  Intruder anon = start_intruder(dir, "intruder-anon", args);
  ASSERT_EQ(anon.process->wait(std::chrono::seconds(120)).value_or(-1), 0) << slurp(anon.out);
  run.cdlab->wait(std::chrono::seconds(300));
  run.cdlab->stop();
  const json a = anon.report();
  SCOPED_TRACE(a.dump());
  EXPECT_GT(a.value("profiles_read", 0), 0);
  EXPECT_GT(a.value("command_readers_matched", 0), 0);
  const Record record(run.dir / "run" / "run.sqlite");
  EXPECT_GT(rows_mentioning(record, "intruder-anon"), 0);
}

}  // namespace
}  // namespace cdlab::security_test

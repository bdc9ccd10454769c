// `cdlab dashboard` beside a real `cdlab run` on loopback: the page's data updates
// between two reads and streams at >= 10 events per second; bad swap, pause and resume
// requests get a clear error and change nothing; a good swap lands at the sample the page
// asked for, a pause holds the plant (past the run's progress timeout) until resume, and all of
// it is recorded in the run (run.sqlite, report.md).
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "run_harness.hpp"

// Last: httplib.h includes <resolv.h>, whose macro _res breaks later headers.
#include <httplib.h>

using namespace cdlab::test;
using cdlab::orchestrator::ChildProcess;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr int kDomain = CDLAB_TEST_DOMAIN;

/// The port of "cdlab dashboard: http://127.0.0.1:PORT/" in the log; -1 until it is there.
int dashboard_port(const fs::path& log) {
  const std::string key = "cdlab dashboard: http://127.0.0.1:";
  const std::string text = slurp(log);
  const auto at = text.find(key);
  if (at == std::string::npos) return -1;
  return std::stoi(text.substr(at + key.size()));
}

/// The fast and slow views of GET /state.
json state(httplib::Client& c) {
  const auto res = c.Get("/state");
  if (!res || res->status != 200) return {};
  return json::parse(res->body);
}

/// Waits until the dashboard's plant sample of arm `arm` reaches `k`.
bool wait_for_sample(httplib::Client& c, const std::string& arm, long long k,
                     std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const json s = state(c);
    if (!s.empty() && s["fast"]["arm"] == arm && s["fast"]["k"].is_number() &&
        s["fast"]["k"].get<long long>() >= k)
      return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

httplib::Result post(httplib::Client& c, const std::string& path, const std::string& body,
                     const char* type = "application/json") {
  return c.Post(path.c_str(), body, type);
}

}  // namespace

TEST(IntegrationDashboard, FollowsARunRefusesBadRequestsAndSwapsAtTheAskedSample) {
  const fs::path dir = fresh_dir("dashboard");
  // One long arm (kArmSamples samples: lockstep runs some thousands a second), so the requests
  // land while it runs.
  constexpr long long kArmSamples = 100000;
  const std::string toml = table1_with(
      {.duration = kArmSamples / 10.0,
       .arms = "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n"});
  ASSERT_FALSE(toml.empty());
  const fs::path scenario = write_file(dir / "dash.toml", toml);
  const std::string domain = std::to_string(kDomain);
  const std::string partition = "dash-" + std::to_string(::getpid());

  ChildProcess dash("cdlab dashboard",
                    {kBin + "/cdlab", "dashboard", "--domain", domain, "--partition", partition,
                     "--listen", "127.0.0.1:0"},
                    (dir / "dashboard.log").string());
  ASSERT_TRUE(wait_for_text(dir / "dashboard.log", "cdlab dashboard: http://",
                            std::chrono::seconds(30), &dash))
      << slurp(dir / "dashboard.log");
  const int port = dashboard_port(dir / "dashboard.log");
  ASSERT_GT(port, 0) << slurp(dir / "dashboard.log");
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(20, 0);

  // The page and its files are served; other paths are not.
  auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_TRUE(contains(page->body, "<canvas id=\"profile-chart\">"));
  EXPECT_EQ(c.Get("/chart.js")->status, 200);
  for (const char* path : {"/../etc/passwd", "/index.html/../../x", "/dashboard.css/../x"}) {
    const auto res = c.Get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_GE(res->status, 400) << path;
    EXPECT_FALSE(contains(res->body, "root:")) << path;
  }

  ChildProcess run("cdlab",
                   {kBin + "/cdlab", "run", scenario.string(), "--out", (dir / "run").string(),
                    "--domain", domain, "--partition", partition, "--progress-timeout", "2"},
                   (dir / "cdlab.log").string());
  ASSERT_TRUE(wait_for_sample(c, "svd", 50, std::chrono::seconds(120)))
      << slurp(dir / "cdlab.log") << slurp(dir / "dashboard.log");

  // Two reads a moment apart: the profile moved on.
  const auto t0 = std::chrono::steady_clock::now();
  const json first = state(c);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const json second = state(c);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(first.empty());
  ASSERT_FALSE(second.empty());
  EXPECT_GT(second["fast"]["k"].get<long long>(), first["fast"]["k"].get<long long>());
  EXPECT_EQ(second["fast"]["profile"]["n"], 5);
  EXPECT_EQ(second["fast"]["actuators"]["limits"]["name"], "CS-1");
  EXPECT_EQ(second["slow"]["controllers"], json::parse(R"(["loopshaping", "qpf", "svd"])"));

  // The event stream: at least 8 "fast" events in one second (10 per second asked), each a
  // later sample than the one before.
  {
    std::string buffer;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    c.Get("/events", [&](const char* data, std::size_t n) {
      buffer.append(data, n);
      return std::chrono::steady_clock::now() < until;
    });
    int fast = 0;
    long long last = -1;
    bool increasing = true;
    for (auto at = buffer.find("event: fast\ndata: "); at != std::string::npos;
         at = buffer.find("event: fast\ndata: ", at + 1)) {
      const auto start = at + 18, end = buffer.find('\n', start);
      if (end == std::string::npos) break;
      const json j = json::parse(buffer.substr(start, end - start));
      const long long k = j["k"].get<long long>();
      increasing = increasing && k > last;
      last = k;
      ++fast;
    }
    EXPECT_GE(fast, 8) << buffer.substr(0, 2000);
    EXPECT_TRUE(increasing);
    EXPECT_TRUE(contains(buffer, "event: slow\ndata: "));
  }

  // Bad requests: a clear error each, and nothing reaches the run.
  auto r = post(c, "/swap", R"({"controller": "nosuch", "at_sample": 100000})");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422);
  EXPECT_TRUE(contains(r->body,
                       "unknown controller 'nosuch': the run's instances are "
                       "loopshaping, qpf, svd"))
      << r->body;
  r = post(c, "/swap", R"({"controller": "qpf", "at_sample": 1})");
  EXPECT_EQ(r->status, 409);
  EXPECT_TRUE(contains(r->body, "sample 1 has passed")) << r->body;
  r = post(c, "/swap", R"({"controller": "qpf", "at_sample": )");
  EXPECT_EQ(r->status, 400);
  EXPECT_TRUE(contains(r->body, "malformed body")) << r->body;
  r = post(c, "/swap", R"({"controller": "qpf"})", "text/plain");
  EXPECT_EQ(r->status, 415);
  EXPECT_EQ(
      run_cdlab({"resume", "--domain", domain, "--partition", partition}, dir / "resume.log", 60),
      1);
  EXPECT_TRUE(contains(slurp(dir / "resume.log"), "refused to resume: arm svd is not paused"))
      << slurp(dir / "resume.log");
  r = post(c, "/resume", "{}");  // not paused: the orchestrator refuses, the page says why
  EXPECT_EQ(r->status, 409);
  EXPECT_TRUE(contains(r->body, "arm svd is not paused")) << r->body;
  r = post(c, "/pause", R"({"at_sample": 1})");
  EXPECT_EQ(r->status, 409);
  EXPECT_TRUE(contains(r->body, "sample 1 has passed")) << r->body;
  r = post(c, "/pause", R"({"controller": "qpf"})");
  EXPECT_EQ(r->status, 400);
  {
    // Another site's name pointed at 127.0.0.1 (DNS rebinding): refused.
    httplib::Headers h{{"Host", "evil.example:" + std::to_string(port)}};
    const auto res = c.Post("/swap", h, R"({"controller": "qpf"})", "application/json");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 403);
  }

  // A good one, 5 s of samples ahead at the rate seen: accepted for exactly that sample.
  const double rate =
      (second["fast"]["k"].get<double>() - first["fast"]["k"].get<double>()) / seconds;
  const long long now = state(c)["fast"]["k"].get<long long>();
  const long long K = now + std::max(2000LL, static_cast<long long>(5.0 * rate));
  ASSERT_LT(K + 1000, kArmSamples) << "the plant runs " << rate << " samples per second";
  r = post(c, "/swap", json{{"controller", "qpf"}, {"at_sample", K}}.dump());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json answer = json::parse(r->body);
  EXPECT_TRUE(answer["accepted"].get<bool>());
  EXPECT_EQ(answer["k"].get<long long>(), K);
  EXPECT_EQ(answer["detail"], "swap to qpf at sample " + std::to_string(K) + " of arm svd");

  // The page's event list shows the hand-over once it happened.
  ASSERT_TRUE(wait_for_sample(c, "svd", K + 10, std::chrono::seconds(120)));
  const json after = state(c);
  EXPECT_EQ(after["fast"]["controller"], "qpf");
  bool handover = false;
  for (const auto& e : after["slow"]["events"])
    handover =
        handover || (e["kind"] == "handover" && contains(e["detail"].get<std::string>(), "'qpf'"));
  EXPECT_TRUE(handover) << after["slow"]["events"].dump(1);

  // Pause: the plant holds before the sample the orchestrator chose, for longer than the run's
  // --progress-timeout (2 s) without failing the run; a swap while paused lands at that very
  // sample; resume lets the arm go on.
  r = post(c, "/pause", "{}");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const long long P = json::parse(r->body)["k"].get<long long>();
  EXPECT_GT(P, K);
  EXPECT_EQ(json::parse(r->body)["detail"], "arm svd pauses before sample " + std::to_string(P));
  r = post(c, "/pause", "{}");
  EXPECT_EQ(r->status, 409);
  EXPECT_TRUE(contains(r->body, "paused already")) << r->body;
  // The same requests from the command line: refused with the reason, exit code 1.
  EXPECT_EQ(
      run_cdlab({"pause", "--domain", domain, "--partition", partition}, dir / "pause.log", 60), 1);
  EXPECT_TRUE(contains(slurp(dir / "pause.log"), "refused to pause: arm svd is paused already"))
      << slurp(dir / "pause.log");
  {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < deadline && !state(c)["fast"]["paused"].get<bool>())
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // The plant's "paused" may come before the relay's last frame (up to 100 ms later).
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const json held = state(c);
  ASSERT_TRUE(held["fast"]["paused"].get<bool>()) << held["fast"].dump();
  std::this_thread::sleep_for(std::chrono::milliseconds(3000));
  const json still = state(c);
  EXPECT_TRUE(still["fast"]["paused"].get<bool>());
  EXPECT_EQ(still["fast"]["k"], held["fast"]["k"]);
  EXPECT_LT(still["fast"]["k"].get<long long>(), P);
  r = post(c, "/swap", json{{"controller", "svd"}, {"at_sample", P - 1}}.dump());
  EXPECT_EQ(r->status, 409) << r->body;  // before the paused sample: refused
  r = post(c, "/swap", R"({"controller": "svd"})");
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(json::parse(r->body)["k"].get<long long>(), P);
  r = post(c, "/resume", "{}");
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(json::parse(r->body)["detail"], "arm svd resumed at sample " + std::to_string(P));
  ASSERT_TRUE(wait_for_sample(c, "svd", P + 10, std::chrono::seconds(60)));

  const auto rc = run.wait(std::chrono::seconds(600));
  ASSERT_TRUE(rc.has_value());
  ASSERT_EQ(*rc, 0) << slurp(dir / "cdlab.log");
  // Recorded at the samples asked for, and only those (the refused requests changed nothing).
  const auto rows = applied_rows(dir / "run" / "run.sqlite", "svd");
  ASSERT_GT(rows.size(), static_cast<std::size_t>(P + 1));
  for (const auto& row : rows)
    ASSERT_EQ(row.controller, row.k < K ? "svd" : row.k < P ? "qpf" : "svd") << row.k;
  const std::string report = slurp(dir / "run" / "report.md");
  EXPECT_TRUE(contains(report, "to qpf at k = " + std::to_string(K))) << report;
  const RunDb db(dir / "run" / "run.sqlite");
  EXPECT_EQ(db.number("SELECT k FROM event WHERE arm = 'svd' AND kind = 'paused'"), P);
  EXPECT_EQ(db.number("SELECT k FROM event WHERE arm = 'svd' AND kind = 'resumed'"), P);

  dash.signal(SIGTERM);
  const auto drc = dash.wait(std::chrono::seconds(10));
  ASSERT_TRUE(drc.has_value()) << "cdlab dashboard did not stop on SIGTERM";
  EXPECT_EQ(*drc, 0) << slurp(dir / "dashboard.log");
  fs::remove_all(dir);
}

// With a token (always beyond loopback; here asked for with --require-token, so the test opens
// no port beyond loopback) every data and control request needs it; the page's files do not
// (they hold no data).
TEST(IntegrationDashboard, ANonLoopbackListenerRequiresTheToken) {
  const fs::path dir = fresh_dir("dashboard-token");
  ChildProcess dash(
      "cdlab dashboard",
      {kBin + "/cdlab", "dashboard", "--domain", std::to_string(kDomain + 1), "--partition",
       "token-" + std::to_string(::getpid()), "--listen", "127.0.0.1:0", "--require-token"},
      (dir / "dashboard.log").string());
  ASSERT_TRUE(wait_for_text(dir / "dashboard.log", "?token=", std::chrono::seconds(30), &dash))
      << slurp(dir / "dashboard.log");
  const std::string log = slurp(dir / "dashboard.log");
  const int port = dashboard_port(dir / "dashboard.log");
  ASSERT_GT(port, 0) << log;
  const auto t = log.find("?token=");
  const std::string token = log.substr(t + 7, 32);
  EXPECT_TRUE(contains(log, "must present the token")) << log;
  httplib::Client c("127.0.0.1", port);
  EXPECT_EQ(c.Get("/")->status, 200);
  EXPECT_EQ(c.Get("/state")->status, 401);
  EXPECT_EQ(c.Get(("/state?token=" + std::string(32, '0')).c_str())->status, 401);
  EXPECT_EQ(c.Get(("/state?token=" + token).c_str())->status, 200);
  auto r = c.Post("/swap", R"({"controller": "a"})", "application/json");
  EXPECT_EQ(r->status, 401);
  EXPECT_TRUE(contains(r->body, "token")) << r->body;
  httplib::Headers h{{"Authorization", "Bearer " + token}};
  r = c.Post("/swap", h, R"({"controller": "a"})", "application/json");
  // Past the token check: no run on this partition.
  EXPECT_EQ(r->status, 503) << r->body;
  dash.signal(SIGTERM);
  EXPECT_EQ(dash.wait(std::chrono::seconds(10)).value_or(-1), 0);
  fs::remove_all(dir);
}

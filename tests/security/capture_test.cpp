// What goes over the wire (docs/SECURITY.md): tcpdump on lo during a `cdlab run`, then a search
// of the capture for the 8-byte little-endian encodings of the profile values the run
// recorded. With --security none is found; in a plain run (the same scenario and seed) most
// are, which shows the search finds them when they are there. Needs root and tcpdump: exits 77
// (skipped) otherwise.

#include <gtest/gtest.h>
#include <signal.h>

#include <cstring>
#include <set>

#include "security_harness.hpp"

namespace cdlab::security_test {
namespace {

constexpr unsigned kSeed = 9091;
constexpr double kDuration = 60.0;  // 600 samples of 5 values

/// UDP ports of `domain` under Cyclone's default port mapping (base 7400, 250 per domain), so
/// concurrent tests on other domains stay out of the capture.
std::string port_filter(int domain) {
  const int base = 7400 + 250 * domain;
  return "udp and portrange " + std::to_string(base) + "-" + std::to_string(base + 249);
}

struct Found {
  std::size_t searched = 0;
  std::size_t found = 0;
};

/// How many distinct recorded values appear in the capture as 8 little-endian bytes.
Found search(const std::string& pcap, const std::vector<double>& values) {
  std::set<std::string> patterns;
  for (const double v : values) {
    if (v == 0.0) continue;  // zeros are everywhere
    unsigned char b[8];
    std::memcpy(b, &v, 8);  // x86-64: little-endian, as CDR on this host sends it
    patterns.emplace(reinterpret_cast<const char*>(b), 8);
  }
  Found f;
  for (const auto& p : patterns) {
    ++f.searched;
    if (pcap.find(p) != std::string::npos) ++f.found;
  }
  return f;
}

Found capture_run(const std::string& name, int domain, const std::vector<std::string>& extra) {
  const fs::path dir = fresh_dir(name);
  const fs::path pcap = dir / "lo.pcap";
  const fs::path tlog = dir / "tcpdump.log";
  // -U: each packet written at once; -Z root: keep writing into this root-owned folder.
  ChildProcess tcpdump("tcpdump",
                       {"tcpdump", "-i", "lo", "-s", "0", "-U", "-B", "16384", "-Z", "root", "-w",
                        pcap.string(), port_filter(domain)},
                       tlog.string());
  if (!wait_for_text(tlog, "listening on", std::chrono::seconds(20)))
    throw std::runtime_error("tcpdump did not start; see " + tlog.string());
  const fs::path scenario = write_scenario(dir, kDuration, kSeed);
  std::vector<std::string> args{
      "run",         scenario.string(), "--domain", std::to_string(domain),
      "--partition", "captured",        "--out",    (dir / "run").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const int rc = run_cdlab(args, dir / "cdlab.log", 300);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  tcpdump.stop();
  EXPECT_EQ(rc, 0) << slurp(dir / "cdlab.log");
  const Record record(dir / "run" / "run.sqlite");
  const auto values = record.profile_values();
  EXPECT_EQ(values.size(), static_cast<std::size_t>(kDuration * 10 * 5));
  const std::string bytes = slurp(pcap);
  EXPECT_GT(bytes.size(), 10000u) << "capture too small: " << slurp(tlog);
  const Found f = search(bytes, values);
  std::fprintf(stderr, "%s: %zu of %zu distinct profile values found in %zu bytes of capture\n",
               name.c_str(), f.found, f.searched, bytes.size());
  return f;
}

TEST(Capture, ASecureRunSendsNoProfileValueInTheClear) {
  const fs::path base = fresh_dir("capture-ca");
  const fs::path security = make_security_dir(base);
  const Found f =
      capture_run("capture-secure", CDLAB_TEST_DOMAIN, {"--security", security.string()});
  EXPECT_GT(f.searched, 1000u);
  EXPECT_EQ(f.found, 0u);
}

TEST(Capture, APlainRunDoesAndTheSearchFindsThem) {
  const Found f = capture_run("capture-plain", CDLAB_TEST_DOMAIN + 1, {});
  EXPECT_GT(f.searched, 1000u);
  // Nearly every value crosses lo at least once (Profile to three readers); allow for a few
  // lost by the capture.
  EXPECT_GT(f.found, f.searched / 2);
}

}  // namespace
}  // namespace cdlab::security_test

int main(int argc, char** argv) {
  const bool has_tcpdump =
      ::access("/usr/bin/tcpdump", X_OK) == 0 || ::access("/usr/sbin/tcpdump", X_OK) == 0;
  if (::geteuid() != 0 || !has_tcpdump) {
    std::fprintf(stderr, "security_capture: needs root and tcpdump; skipped\n");
    return 77;
  }
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}

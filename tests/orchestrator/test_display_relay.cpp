// The display relay (orchestrator/run/src/display_relay.hpp) over loopback DDS on its own domain:
// what a display gets for a stream of samples, with the time passed in (no clock is read, so
// the decimation is checked exactly): at most one Profile and AppliedInput per period, the
// latest when the period is over, repeats never, the last one of a lull at the next flush, and
// a RESET for a display that joins later (transient-local).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/participant.hpp"
#include "cdlab/dds/qos.hpp"
#include "cdlab/dds/sample.hpp"
#include "cdlab/dds/topics.hpp"
#include "display_relay.hpp"

using cdlab::orchestrator::DisplayRelay;
namespace dds = cdlab::dds;
using namespace std::chrono_literals;

namespace {

constexpr int kDomain = CDLAB_TEST_DOMAIN;

template <class T>
struct Display {
  Display(const dds::Participant& p, const char* topic, const dds::Qos& q)
      : topic_(p, topic), sub(p, topic_, q) {}
  /// Every k that arrives within `wait` (stops early once `expected` have come).
  std::vector<unsigned long long> ks(std::size_t expected, std::chrono::milliseconds wait) {
    std::vector<unsigned long long> out;
    const auto deadline = std::chrono::steady_clock::now() + wait;
    while (std::chrono::steady_clock::now() < deadline && out.size() < expected) {
      while (sub.take()) out.push_back(sub.sample().k);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    while (sub.take()) out.push_back(sub.sample().k);
    return out;
  }
  dds::Topic<T> topic_;
  dds::Subscription<T> sub;
};

}  // namespace

TEST(DisplayRelay, RelaysTheLatestSampleAtMostOncePerPeriodAndTheResetForLateJoiners) {
  const std::string partition = "relay-" + std::to_string(::getpid());
  dds::Participant source(kDomain, partition, {});
  dds::Participant display(kDomain, partition, {});
  DisplayRelay relay(source);
  Display<cdlab_msg_Profile> profiles(display, dds::kDisplayProfileTopic,
                                      dds::display_data_reader_qos(64));
  Display<cdlab_msg_AppliedInput> applied(display, dds::kDisplayAppliedTopic,
                                          dds::display_data_reader_qos(64));
  // Best-effort: a sample written before the match is gone, so wait for it.
  for (int i = 0; i < 500; ++i) {
    if (profiles.sub.reader().matched_writers() > 0 && applied.sub.reader().matched_writers() > 0)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GT(profiles.sub.reader().matched_writers(), 0u);

  dds::Sample<cdlab_msg_Profile> p;
  dds::Sample<cdlab_msg_AppliedInput> a;
  dds::assign_string(p->run_id, "r");
  dds::assign_string(a->run_id, "r");
  dds::assign_string(a->controller_id, "svd");
  dds::assign_string(a->reason, "");
  dds::assign(p->y, Eigen::VectorXd::Constant(5, 1.0));
  const auto t0 = std::chrono::steady_clock::time_point{} + 1h;
  // Samples 1 ms apart for 120 ms; sample 30 is repeated (repeat = true) right after.
  for (unsigned long long k = 0; k < 120; ++k) {
    const auto now = t0 + std::chrono::milliseconds(k);
    p->k = k;
    p->repeat = false;
    relay.profile(*p, now);
    if (k == 30) {
      p->repeat = true;
      relay.profile(*p, now + 100ms);  // would be due, but a repeat is not new
    }
    a->k = k;
    relay.applied(*a, now);
  }
  // Due at 0, 50 and 100 ms: Profile k, and the latest AppliedInput then, that of k - 1 (it
  // comes after its Profile; at 0 there is none yet).
  EXPECT_EQ(profiles.ks(3, 2000ms), (std::vector<unsigned long long>{0, 50, 100}));
  EXPECT_EQ(applied.ks(2, 2000ms), (std::vector<unsigned long long>{49, 99}));
  // A lull: nothing new arrives; the flush after the period sends the latest (119).
  relay.flush(t0 + 130ms);  // 30 ms after the last relay: not yet
  relay.flush(t0 + 150ms);
  relay.flush(t0 + 300ms);  // nothing new: nothing more
  EXPECT_EQ(profiles.ks(2, 500ms), (std::vector<unsigned long long>{119}));
  EXPECT_EQ(applied.ks(2, 500ms), (std::vector<unsigned long long>{119}));

  // The RESET: a display that joins after it was sent still gets it.
  dds::Sample<cdlab_msg_Control> reset;
  dds::assign_string(reset->run_id, "r");
  reset->seq = 7;
  reset->command = cdlab_msg_CONTROL_RESET;
  dds::assign_string(reset->arm, "svd");
  relay.reset(*reset);
  dds::Participant late(kDomain, partition, {});
  dds::Topic<cdlab_msg_Control> topic(late, dds::kDisplayResetTopic);
  dds::Subscription<cdlab_msg_Control> resets(late, topic, dds::display_reset_qos());
  bool got = false;
  for (int i = 0; i < 300 && !got; ++i) {
    got = resets.take();
    if (!got) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(got);
  EXPECT_EQ(resets.sample().seq, 7u);
  EXPECT_STREQ(resets.sample().arm, "svd");
}

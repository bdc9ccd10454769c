// The checks of the page's requests: every bad request is refused with a status and a reason,
// the listen address and the token.
#include <gtest/gtest.h>

#include "cdlab/dashboard/requests.hpp"

using namespace cdlab::dashboard;

namespace {

RunView run() {
  RunView r;
  r.controllers = {"svd", "qpf"};
  r.arms = {"svd", "qpf-cs1"};
  r.arm = "svd";
  r.latest_k = 100;
  return r;
}

RequestError refused(const std::string& body, const RunView& r = run()) {
  const auto out = parse_swap(body, r);
  if (!std::holds_alternative<RequestError>(out)) {
    ADD_FAILURE() << body << " was accepted";
    return {};
  }
  return std::get<RequestError>(out);
}

}  // namespace

TEST(Requests, PauseTakesAnOptionalSampleAndResumeNoField) {
  const auto none = parse_pause("{}", run());
  ASSERT_TRUE(std::holds_alternative<PauseBody>(none));
  EXPECT_EQ(std::get<PauseBody>(none).at_sample, 0u);
  const auto at = parse_pause(R"({"at_sample": 400})", run());
  ASSERT_TRUE(std::holds_alternative<PauseBody>(at));
  EXPECT_EQ(std::get<PauseBody>(at).at_sample, 400u);
  EXPECT_FALSE(parse_resume("{}").has_value());
}

TEST(Requests, BadPauseAndResumeBodiesAreRefusedWithAReason) {
  const auto pause_error = [](const std::string& body) {
    const auto out = parse_pause(body, run());
    EXPECT_TRUE(std::holds_alternative<RequestError>(out)) << body;
    return std::holds_alternative<RequestError>(out) ? std::get<RequestError>(out)
                                                     : RequestError{0, ""};
  };
  EXPECT_EQ(pause_error(R"({"at_sample": 100})").status, 409);  // the plant is at 100
  EXPECT_NE(pause_error(R"({"at_sample": 100})").message.find("has passed"), std::string::npos);
  EXPECT_EQ(pause_error(R"({"at_sample": -3})").status, 400);
  EXPECT_EQ(pause_error(R"({"at_sample": 2.5})").status, 400);
  EXPECT_EQ(pause_error(R"({"controller": "svd"})").status, 400);
  EXPECT_EQ(pause_error("[]").status, 400);
  EXPECT_EQ(pause_error("pause").status, 400);
  EXPECT_EQ(pause_error(std::string(kMaxBodyBytes + 1, ' ')).status, 413);
  const auto resume_error = parse_resume(R"({"at_sample": 5})");
  ASSERT_TRUE(resume_error.has_value());
  EXPECT_EQ(resume_error->status, 400);
  EXPECT_NE(resume_error->message.find("no fields"), std::string::npos);
  EXPECT_TRUE(parse_resume("not json").has_value());
}

TEST(Requests, AcceptsAWellFormedSwap) {
  const auto out = parse_swap(R"({"controller": "qpf", "at_sample": 150})", run());
  ASSERT_TRUE(std::holds_alternative<SwapBody>(out));
  const auto& b = std::get<SwapBody>(out);
  EXPECT_EQ(b.controller, "qpf");
  EXPECT_EQ(b.at_sample, 150u);
  EXPECT_TRUE(b.arm.empty());
  // No sample: the orchestrator chooses; a later arm: any sample of it.
  EXPECT_TRUE(std::holds_alternative<SwapBody>(parse_swap(R"({"controller": "qpf"})", run())));
  EXPECT_TRUE(std::holds_alternative<SwapBody>(
      parse_swap(R"({"controller": "svd", "arm": "qpf-cs1", "at_sample": 5})", run())));
  // Nothing known of the run yet: the orchestrator decides.
  EXPECT_TRUE(
      std::holds_alternative<SwapBody>(parse_swap(R"({"controller": "x", "at_sample": 1})", {})));
}

TEST(Requests, RefusesBadSwapsWithAReason) {
  auto e = refused(R"({"controller": "nope", "at_sample": 150})");
  EXPECT_EQ(e.status, 422);
  EXPECT_EQ(e.message, "unknown controller 'nope': the run's instances are svd, qpf");
  e = refused(R"({"controller": "qpf", "at_sample": 100})");
  EXPECT_EQ(e.status, 409);
  EXPECT_EQ(e.message, "sample 100 has passed: the plant is at sample 100");
  EXPECT_EQ(refused(R"({"controller": "qpf", "at_sample": 3})").status, 409);
  EXPECT_EQ(refused(R"({"controller": "qpf", "arm": "zzz"})").status, 422);
  for (const char* body :
       {"", "{", "[1]", "null", R"({"at_sample": 5})", R"({"controller": 5})",
        R"({"controller": ""})", R"({"controller": "a b"})", R"({"controller": "<script>"})",
        R"({"controller": "qpf", "at_sample": -1})", R"({"controller": "qpf", "at_sample": 1.5})",
        R"({"controller": "qpf", "at_sample": "200"})", R"({"controller": "qpf", "x": 1})",
        R"({"controller": "qpf", "arm": 3})"}) {
    e = refused(body);
    EXPECT_EQ(e.status, 400) << body;
    EXPECT_EQ(e.message.rfind("malformed body", 0), 0u) << body << ": " << e.message;
    // Request text is never echoed unless it is a valid name.
    EXPECT_EQ(e.message.find("<script>"), std::string::npos);
  }
  EXPECT_EQ(refused(R"({"controller": "qpf", "<b>": 1})").message.find("<b>"), std::string::npos);
  EXPECT_EQ(refused(std::string(5000, ' ')).status, 413);
  EXPECT_EQ(refused(R"({"controller": ")" + std::string(65, 'a') + "\"}").status, 400);
}

TEST(Requests, ListenAddressAndLoopback) {
  auto a = parse_listen("127.0.0.1:8080");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 8080);
  EXPECT_TRUE(a.loopback());
  EXPECT_TRUE(parse_listen("127.1.2.3:0").loopback());
  EXPECT_TRUE(parse_listen("localhost:1").loopback());
  a = parse_listen("[::1]:9000");
  EXPECT_EQ(a.host, "::1");
  EXPECT_TRUE(a.loopback());
  EXPECT_FALSE(parse_listen("0.0.0.0:8080").loopback());
  EXPECT_FALSE(parse_listen("192.168.1.5:8080").loopback());
  EXPECT_FALSE(parse_listen("[::]:8080").loopback());
  EXPECT_FALSE(parse_listen("127.0.0.256:80").loopback());
  EXPECT_FALSE(parse_listen("127.0.0.1.evil.example:80").loopback());
  for (const char* bad : {"", "8080", "127.0.0.1", "127.0.0.1:", "127.0.0.1:65536", ":80",
                          "127.0.0.1:80x", "a/b:80", "[::1]80"})
    EXPECT_THROW(parse_listen(bad), std::invalid_argument) << bad;
}

TEST(Requests, TokenMatchesExactlyAndNeverWhenEmpty) {
  EXPECT_TRUE(token_matches("abc123", "abc123"));
  EXPECT_FALSE(token_matches("abc123", "abc12"));
  EXPECT_FALSE(token_matches("abc123", "abc1234"));
  EXPECT_FALSE(token_matches("abc123", "abd123"));
  EXPECT_FALSE(token_matches("", ""));
}

TEST(Requests, HostHeaderMustNameThisServerOnLoopback) {
  const auto lo = parse_listen("127.0.0.1:0");
  EXPECT_TRUE(host_allowed("127.0.0.1:8123", lo, 8123));
  EXPECT_TRUE(host_allowed("localhost:8123", lo, 8123));
  EXPECT_FALSE(host_allowed("127.0.0.1:8124", lo, 8123));
  EXPECT_FALSE(host_allowed("evil.example:8123", lo, 8123));
  EXPECT_FALSE(host_allowed("", lo, 8123));
  EXPECT_TRUE(host_allowed("[::1]:9000", parse_listen("[::1]:9000"), 9000));
  // Elsewhere the token guards, whatever name the host is reached by.
  EXPECT_TRUE(host_allowed("mill-display:8080", parse_listen("0.0.0.0:8080"), 8080));
}

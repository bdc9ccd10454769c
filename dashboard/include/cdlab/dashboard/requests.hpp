#pragma once
// What the dashboard's HTTP side accepts, checked before anything is sent to the run (issue
// 17: a bad request gets a clear error and changes nothing). Pure: no HTTP, no DDS.
//
//   POST /swap   {"controller": NAME, "at_sample": K, "arm": ARM}; controller required, K an
//                integer >= 0 (0: the orchestrator chooses, --swap-lead ahead), arm optional
//                (empty: the arm running). Names: 1-64 of [A-Za-z0-9_.-] (what a scenario
//                table name may be). A controller not of the run, a sample that has passed in
//                the running arm, an unknown arm, any other field or a body that is not one
//                JSON object of at most kMaxBodyBytes is refused with an HTTP status and why.
//   POST /pause  {} or {"at_sample": K}: the running arm stops before K (0 or absent: the
//                orchestrator chooses); a sample that has passed, any other field, a body that
//                is not one JSON object: refused.
//   POST /resume {}: no field at all.
//   listen       HOST:PORT ([::1]:PORT for IPv6). Loopback (127.0.0.0/8, ::1, localhost)
//                needs no token; any other address does.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace cdlab::dashboard {

inline constexpr std::size_t kMaxBodyBytes = 4096;
inline constexpr std::size_t kMaxNameBytes = 64;

struct SwapBody {
  std::string controller;
  std::string arm;  ///< empty: the arm running
  std::uint64_t at_sample = 0;
};

/// A refused request: the HTTP status and a sentence for the page.
struct RequestError {
  int status = 400;
  std::string message;
};

/// What the page's request is checked against (what the dashboard knows of the run).
struct RunView {
  std::vector<std::string> controllers;   ///< empty: not known yet (the orchestrator decides)
  std::vector<std::string> arms;          ///< empty: not known yet
  std::string arm;                        ///< the arm running
  std::optional<std::uint64_t> latest_k;  ///< the newest plant sample of the running arm
};

/// Whether `name` is 1-64 bytes of [A-Za-z0-9_.-].
bool valid_name(std::string_view name);

std::variant<SwapBody, RequestError> parse_swap(std::string_view body, const RunView& run);

struct PauseBody {
  std::uint64_t at_sample = 0;  ///< 0: the orchestrator chooses
};
std::variant<PauseBody, RequestError> parse_pause(std::string_view body, const RunView& run);
/// nullopt: a good RESUME body ({}).
std::optional<RequestError> parse_resume(std::string_view body);

struct ListenAddress {
  std::string host;  ///< without brackets
  int port = 8080;   ///< 0: any free port (the one bound is printed)
  bool loopback() const;
};
/// Parses HOST:PORT; throws std::invalid_argument naming --listen and the value.
ListenAddress parse_listen(std::string_view text);
/// 127.0.0.0/8 written as a dotted quad, ::1, localhost.
bool is_loopback_host(std::string_view host);

/// Whether a request's Host header names this server (HOST:PORT of --listen or, on loopback,
/// 127.0.0.1, localhost or [::1] with the bound port). On loopback this refuses pages of other
/// sites whose name was re-pointed at 127.0.0.1 (DNS rebinding); elsewhere the token guards.
bool host_allowed(std::string_view host_header, const ListenAddress& listen, int bound_port);

/// Compares in time independent of where they differ (a token is a secret).
bool token_matches(std::string_view expected, std::string_view given);

}  // namespace cdlab::dashboard

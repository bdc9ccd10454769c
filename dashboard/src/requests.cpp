#include "cdlab/dashboard/requests.hpp"

#include <algorithm>
#include <charconv>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace cdlab::dashboard {

namespace {

std::string list(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

/// A name from the request, quoted for a message: only valid names are echoed, so no
/// request text of any shape reaches the page or a log.
std::string named(std::string_view name) {
  // Appended, not "'" + std::string: GCC 12 -Wrestrict misreads that (and CI has -Werror).
  return valid_name(name) ? std::string("'").append(name).append("'") : "(not a valid name)";
}

bool parse_octet(std::string_view s, int& out) {
  if (s.empty() || s.size() > 3) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size() && out <= 255;
}

}  // namespace

bool valid_name(std::string_view name) {
  if (name.empty() || name.size() > kMaxNameBytes) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-' || c == '.';
  });
}

namespace {

/// The body as one JSON object of at most kMaxBodyBytes whose fields are among `fields`.
std::variant<nlohmann::json, RequestError> parse_object(std::string_view body,
                                                        const std::vector<std::string>& fields,
                                                        const char* example) {
  if (body.size() > kMaxBodyBytes)
    return RequestError{413, "request body of " + std::to_string(body.size()) + " bytes; at most " +
                                 std::to_string(kMaxBodyBytes)};
  auto j = nlohmann::json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return RequestError{400, "malformed body: not JSON"};
  if (!j.is_object())
    return RequestError{400,
                        std::string("malformed body: a JSON object ") + example + " is expected"};
  for (const auto& item : j.items())
    if (std::find(fields.begin(), fields.end(), item.key()) == fields.end())
      return RequestError{400, "malformed body: unknown field " + named(item.key()) +
                                   (fields.empty() ? std::string(" (no fields)")
                                                   : " (fields: " + list(fields) + ")")};
  return j;
}

/// "at_sample" of `j` into `out` (absent: left as it is).
std::optional<RequestError> at_sample_of(const nlohmann::json& j, std::uint64_t& out) {
  const auto k = j.find("at_sample");
  if (k == j.end()) return std::nullopt;
  // Integers only: 12.5 or "12" is a mistake, not a sample.
  if (k->is_number_unsigned()) {
    out = k->get<std::uint64_t>();
    return std::nullopt;
  }
  if (k->is_number_integer())
    return RequestError{400, "malformed body: \"at_sample\" must be >= 0"};
  return RequestError{400, "malformed body: \"at_sample\" must be an integer"};
}

std::optional<RequestError> passed(std::uint64_t at_sample, const RunView& run) {
  if (at_sample > 0 && run.latest_k && at_sample <= *run.latest_k)
    return RequestError{409, "sample " + std::to_string(at_sample) +
                                 " has passed: the plant is at sample " +
                                 std::to_string(*run.latest_k)};
  return std::nullopt;
}

}  // namespace

std::variant<SwapBody, RequestError> parse_swap(std::string_view body, const RunView& run) {
  auto parsed =
      parse_object(body, {"controller", "at_sample", "arm"}, "{\"controller\", \"at_sample\"}");
  if (auto* e = std::get_if<RequestError>(&parsed)) return *e;
  const nlohmann::json& j = std::get<nlohmann::json>(parsed);
  SwapBody out;
  const auto c = j.find("controller");
  if (c == j.end() || !c->is_string())
    return RequestError{400, "malformed body: \"controller\" (a string) is required"};
  out.controller = c->get<std::string>();
  if (!valid_name(out.controller))
    return RequestError{400,
                        "malformed body: \"controller\" must be 1-64 characters of "
                        "A-Z a-z 0-9 _ . -"};
  if (const auto a = j.find("arm"); a != j.end()) {
    if (!a->is_string()) return RequestError{400, "malformed body: \"arm\" must be a string"};
    out.arm = a->get<std::string>();
    if (!out.arm.empty() && !valid_name(out.arm))
      return RequestError{400,
                          "malformed body: \"arm\" must be 1-64 characters of "
                          "A-Z a-z 0-9 _ . -"};
  }
  if (auto e = at_sample_of(j, out.at_sample)) return *e;
  if (!run.controllers.empty() && std::find(run.controllers.begin(), run.controllers.end(),
                                            out.controller) == run.controllers.end())
    return RequestError{422, "unknown controller " + named(out.controller) +
                                 ": the run's instances are " + list(run.controllers)};
  if (!out.arm.empty() && !run.arms.empty() &&
      std::find(run.arms.begin(), run.arms.end(), out.arm) == run.arms.end())
    return RequestError{422,
                        "unknown arm " + named(out.arm) + ": the run's arms are " + list(run.arms)};
  const bool running_arm = out.arm.empty() || out.arm == run.arm;
  if (running_arm)
    if (auto e = passed(out.at_sample, run)) return *e;
  return out;
}

std::variant<PauseBody, RequestError> parse_pause(std::string_view body, const RunView& run) {
  auto parsed = parse_object(body, {"at_sample"}, "{} or {\"at_sample\"}");
  if (auto* e = std::get_if<RequestError>(&parsed)) return *e;
  PauseBody out;
  if (auto e = at_sample_of(std::get<nlohmann::json>(parsed), out.at_sample)) return *e;
  if (auto e = passed(out.at_sample, run)) return *e;
  return out;
}

std::optional<RequestError> parse_resume(std::string_view body) {
  auto parsed = parse_object(body, {}, "{}");
  if (auto* e = std::get_if<RequestError>(&parsed)) return *e;
  return std::nullopt;
}

bool is_loopback_host(std::string_view host) {
  if (host == "localhost" || host == "::1") return true;
  int octets[4];
  std::size_t start = 0;
  for (int i = 0; i < 4; ++i) {
    const std::size_t dot = i < 3 ? host.find('.', start) : host.size();
    if (dot == std::string_view::npos) return false;
    if (!parse_octet(host.substr(start, dot - start), octets[i])) return false;
    start = dot + 1;
  }
  return octets[0] == 127;
}

bool ListenAddress::loopback() const { return is_loopback_host(host); }

ListenAddress parse_listen(std::string_view text) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("--listen " + std::string(text.substr(0, 100)) + ": " + why);
  };
  ListenAddress out;
  std::string_view port;
  if (!text.empty() && text.front() == '[') {
    const auto close = text.find("]:");
    if (close == std::string_view::npos) throw bad("expected [IPV6]:PORT");
    out.host = std::string(text.substr(1, close - 1));
    port = text.substr(close + 2);
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string_view::npos) throw bad("expected HOST:PORT");
    out.host = std::string(text.substr(0, colon));
    port = text.substr(colon + 1);
  }
  if (out.host.empty() || out.host.size() > 253) throw bad("no host");
  for (char c : out.host)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
          c == '-' || c == ':'))
      throw bad("the host may contain only letters, digits, '.', '-' and ':'");
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), out.port);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || out.port < 0 ||
      out.port > 65535)
    throw bad("the port must be 0..65535");
  return out;
}

bool host_allowed(std::string_view host_header, const ListenAddress& listen, int bound_port) {
  if (!listen.loopback()) return true;
  const std::string port = std::string(":").append(std::to_string(bound_port));
  for (const std::string& host :
       {std::string("127.0.0.1"), std::string("localhost"), std::string("[::1]"), listen.host,
        listen.host.find(':') != std::string::npos
            ? std::string("[").append(listen.host).append("]")
            : listen.host})
    if (host_header == host + port) return true;
  return false;
}

bool token_matches(std::string_view expected, std::string_view given) {
  unsigned char diff = expected.size() == given.size() ? 0 : 1;
  for (std::size_t i = 0; i < expected.size(); ++i)
    diff |= static_cast<unsigned char>(expected[i] ^ (i < given.size() ? given[i] : 0));
  return diff == 0 && !expected.empty();
}

}  // namespace cdlab::dashboard

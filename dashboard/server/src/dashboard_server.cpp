// `cdlab dashboard`: the HTTP side (cdlab/dashboard_server/dashboard_server.hpp lists the routes).

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <variant>

#include "cdlab/dashboard/json_text.hpp"
#include "cdlab/dashboard/requests.hpp"
#include "cdlab/dashboard_server/dashboard_server.hpp"
#include "cdlab/dds/signals.hpp"
#include "cdlab/process/child_process.hpp"
#include "cdlab/remote/remote.hpp"
#include "dashboard_feed.hpp"

// Last: <resolv.h>, which httplib.h includes, defines the macro _res, a name Eigen's headers
// (included above through the config) use for variables.
#include <httplib.h>

namespace cdlab::dashboard {

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

/// Largest file the server holds in memory (Chart.js is about 200 KB).
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t{8} << 20;
/// A stream with nothing new sends a comment this often, so a closed page is noticed.
constexpr auto kKeepAlive = std::chrono::seconds(5);

std::string read_file(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || !std::filesystem::is_regular_file(path))
    throw std::runtime_error("cannot read " + path);
  if (size > kMaxFileBytes)
    throw std::runtime_error(path + " is larger than " + std::to_string(kMaxFileBytes) + " bytes");
  std::ifstream in(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in && !in.eof()) throw std::runtime_error("cannot read " + path);
  return text;
}

/// 32 hex digits from the kernel's random source.
std::string make_token() {
  std::ifstream in("/dev/urandom", std::ios::binary);
  unsigned char bytes[16];
  if (!in.read(reinterpret_cast<char*>(bytes), sizeof bytes))
    throw std::runtime_error("cannot read /dev/urandom for the token");
  static const char* hex = "0123456789abcdef";
  std::string t;
  for (unsigned char b : bytes) {
    t += hex[b >> 4];
    t += hex[b & 15];
  }
  return t;
}

void error(httplib::Response& res, int status, const std::string& why) {
  res.status = status;
  res.set_content(dashboard::dump(json{{"error", why}}), "application/json");
}

struct StaticFile {
  std::string body;
  const char* type;
};

class Server {
 public:
  Server(const DashboardOptions& o, DashboardFeed& feed)
      : o_(o), feed_(feed), listen_(dashboard::parse_listen(o.listen)) {
    const std::string dir = o.web_dir.empty()
                                ? orchestrator::executable_dir() + "/../share/cdlab/dashboard"
                                : o.web_dir;
    files_["/"] = {read_file(dir + "/index.html"), "text/html; charset=utf-8"};
    files_["/dashboard.js"] = {read_file(dir + "/dashboard.js"), "text/javascript; charset=utf-8"};
    files_["/dashboard.css"] = {read_file(dir + "/dashboard.css"), "text/css; charset=utf-8"};
    try {
      files_["/chart.js"] = {read_file(o.chartjs), "text/javascript; charset=utf-8"};
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string(e.what()) +
                               " (Chart.js: Debian package libjs-chart.js, or --chartjs FILE)");
    }
    if (!listen_.loopback() || o.require_token) token_ = make_token();
    setup();
  }

  int run() {
    port_ = listen_.port == 0
                ? http_.bind_to_any_port(listen_.host)
                : (http_.bind_to_port(listen_.host, listen_.port) ? listen_.port : -1);
    if (port_ < 0) {
      std::fprintf(stderr, "cdlab dashboard: cannot listen on %s\n", o_.listen.c_str());
      return 1;
    }
    const std::string host = listen_.host.find(':') != std::string::npos
                                 ? std::string("[").append(listen_.host).append("]")
                                 : listen_.host;
    std::printf("cdlab dashboard: http://%s:%d/%s\n", host.c_str(), port_,
                token_.empty() ? "" : ("?token=" + token_).c_str());
    if (!token_.empty())
      std::printf(
          "cdlab dashboard: %s: every request for data or control must present the "
          "token above\n",
          listen_.loopback() ? "--require-token" : "not a loopback address");
    std::fflush(stdout);
    dds::StopSignals signals;
    std::thread watcher([this] {
      while (!dds::StopSignals::requested() && !stopping_)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      stop();
    });
    const bool ok = http_.listen_after_bind();
    stop();
    watcher.join();
    return ok || dds::StopSignals::requested() ? 0 : 1;
  }

 private:
  void stop() {
    {
      std::lock_guard lock(wake_mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    http_.stop();
  }

  bool needs_token(const std::string& path) const {
    return !token_.empty() && files_.find(path) == files_.end();
  }

  bool token_given(const httplib::Request& req) const {
    const std::string auth = req.get_header_value("Authorization");
    const std::string bearer = "Bearer ";
    if (auth.rfind(bearer, 0) == 0 && dashboard::token_matches(token_, auth.substr(bearer.size())))
      return true;
    return req.has_param("token") && dashboard::token_matches(token_, req.get_param_value("token"));
  }

  void setup() {
    // Each /events stream holds a thread: room for the streams and a few plain requests.
    const auto threads = static_cast<std::size_t>(o_.max_clients) + 4;
    http_.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
    http_.set_payload_max_length(dashboard::kMaxBodyBytes);
    http_.set_keep_alive_max_count(100);
    http_.set_read_timeout(5, 0);
    http_.set_write_timeout(5, 0);
    http_.set_default_headers(
        {{"X-Content-Type-Options", "nosniff"},
         {"Cache-Control", "no-store"},
         {"Referrer-Policy", "no-referrer"},
         {"Content-Security-Policy",
          "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
          "connect-src 'self'; frame-ancestors 'none'"}});
    http_.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (!dashboard::host_allowed(req.get_header_value("Host"), listen_, port_)) {
        error(res, 403, "the Host header does not name this dashboard");
        return httplib::Server::HandlerResponse::Handled;
      }
      if (needs_token(req.path) && !token_given(req)) {
        error(res, 401,
              "this dashboard requires the token printed at its start (Authorization: Bearer "
              "TOKEN, or ?token=TOKEN)");
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });
    http_.set_exception_handler(
        [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
          std::string why = "internal error";
          try {
            if (ep) std::rethrow_exception(ep);
          } catch (const std::exception& e) {
            why = e.what();
          } catch (...) {
          }
          error(res, 500, why);
        });
    for (const auto& [path, file] : files_) {
      const StaticFile* f = &file;
      http_.Get(path, [f](const httplib::Request&, httplib::Response& res) {
        res.set_content(f->body, f->type);
      });
    }
    http_.Get("/state", [this](const httplib::Request&, httplib::Response& res) {
      res.set_content(std::string("{\"fast\":")
                          .append(fast().second)
                          .append(",\"slow\":")
                          .append(slow().second)
                          .append("}"),
                      "application/json");
    });
    http_.Get("/events", [this](const httplib::Request&, httplib::Response& res) {
      if (clients_.fetch_add(1) >= o_.max_clients) {
        clients_.fetch_sub(1);
        error(res, 503, "at most " + std::to_string(o_.max_clients) + " pages at once");
        return;
      }
      auto seen = std::make_shared<Seen>();
      res.set_chunked_content_provider(
          "text/event-stream",
          [this, seen](std::size_t, httplib::DataSink& sink) { return stream(*seen, sink); },
          [this](bool) { clients_.fetch_sub(1); });
    });
    http_.Post("/swap",
               [this](const httplib::Request& req, httplib::Response& res) { swap(req, res); });
    http_.Post("/pause",
               [this](const httplib::Request& req, httplib::Response& res) { pause(req, res); });
    http_.Post("/resume",
               [this](const httplib::Request& req, httplib::Response& res) { resume(req, res); });
  }

  struct Seen {
    std::uint64_t fast = ~std::uint64_t{0}, slow = ~std::uint64_t{0};
    Clock::time_point slow_sent{}, written{};
    Clock::time_point next{};  ///< when the next fast event is due (a fixed rate, no drift)
    bool first = true;
  };

  /// One step of an /events stream: waits a period, then writes what changed.
  bool stream(Seen& seen, httplib::DataSink& sink) {
    const auto period = std::chrono::milliseconds(o_.period_ms);
    if (!seen.first) {
      std::unique_lock lock(wake_mutex_);
      wake_.wait_until(lock, seen.next, [this] { return stopping_.load(); });
    }
    if (stopping_) return false;
    // Due times a period apart, so the page gets 1000 / period_ms events a second, not a
    // little fewer; a stream that fell behind (a slow page) starts again from now.
    const bool behind = seen.first || Clock::now() - seen.next > period;
    seen.next = behind ? Clock::now() + period : seen.next + period;
    std::string out;
    if (seen.first) out = "retry: 1000\n\n";
    seen.first = false;
    const auto now = Clock::now();
    const auto [fv, ftext] = fast();
    if (fv != seen.fast) {
      out += "event: fast\ndata: " + ftext + "\n\n";
      seen.fast = fv;
    }
    if (now - seen.slow_sent >= std::chrono::milliseconds(o_.slow_period_ms)) {
      const auto [sv, stext] = slow();
      if (sv != seen.slow) {
        out += "event: slow\ndata: " + stext + "\n\n";
        seen.slow = sv;
        seen.slow_sent = now;
      }
    }
    if (out.empty() && now - seen.written >= kKeepAlive) out = ": keep-alive\n\n";
    if (out.empty()) return true;
    seen.written = now;
    return sink.write(out.data(), out.size());
  }

  /// The fast view's text, built once per model version whatever the number of pages.
  std::pair<std::uint64_t, std::string> fast() {
    std::lock_guard lock(cache_mutex_);
    const auto v = feed_.read([](const dashboard::LiveModel& m) { return m.version(); });
    if (v != fast_version_ || fast_text_.empty()) {
      auto [version, j] = feed_.read([](const dashboard::LiveModel& m) {
        return std::pair{m.version(), m.fast_json()};
      });
      fast_version_ = version;
      fast_text_ = dashboard::dump(j);
    }
    return {fast_version_, fast_text_};
  }
  std::pair<std::uint64_t, std::string> slow() {
    std::lock_guard lock(cache_mutex_);
    const auto v = feed_.read([](const dashboard::LiveModel& m) { return m.slow_version(); });
    if (v != slow_version_ || slow_text_.empty()) {
      auto [version, j] = feed_.read([](const dashboard::LiveModel& m) {
        return std::pair{m.slow_version(), m.slow_json()};
      });
      slow_version_ = version;
      slow_text_ = dashboard::dump(j);
    }
    return {slow_version_, slow_text_};
  }

  /// What the model knows of the run, for checking a request; its run id ("" : none yet).
  std::string run_view(dashboard::RunView& view) {
    std::string run_id;
    feed_.read([&](const dashboard::LiveModel& m) {
      view.controllers = m.controllers();
      view.arms = m.arms();
      view.arm = m.arm();
      view.latest_k = m.latest_sample();
      run_id = m.run_id();
      return 0;
    });
    return run_id;
  }

  /// Cross-site forms cannot send application/json without asking first (CORS preflight,
  /// which this server never grants): a page of another site cannot send a request.
  static bool json_body(const httplib::Request& req, httplib::Response& res) {
    if (req.get_header_value("Content-Type").rfind("application/json", 0) == 0) return true;
    error(res, 415, "the body must be JSON (Content-Type: application/json)");
    return false;
  }

  /// Sends one request to the orchestrator (one at a time) and answers the page with its
  /// answer: 200 accepted, 409 refused (the orchestrator's reason), 503 no answer.
  template <class Ask>
  void relay(httplib::Response& res, const std::string& asked, Ask&& ask) {
    std::unique_lock busy(request_mutex_, std::try_to_lock);
    if (!busy.owns_lock()) return error(res, 429, "another request is being answered; try again");
    orchestrator::SwapAnswer a;
    try {
      a = ask();
    } catch (const std::exception& e) {
      feed_.note("refused", "page: " + asked + ": " + e.what());
      return error(res, 503, e.what());
    }
    feed_.note(a.accepted ? "request" : "refused",
               "page: " + asked + ": " + (a.accepted ? "accepted: " : "refused: ") + a.detail);
    json out{{"accepted", a.accepted}, {"k", a.k}, {"run_id", a.run_id}, {"detail", a.detail}};
    if (!a.accepted) out["error"] = a.detail;
    res.status = a.accepted ? 200 : 409;
    res.set_content(dashboard::dump(out), "application/json");
  }

  void swap(const httplib::Request& req, httplib::Response& res) {
    if (!json_body(req, res)) return;
    dashboard::RunView view;
    const std::string run_id = run_view(view);
    const auto parsed = dashboard::parse_swap(req.body, view);
    if (const auto* e = std::get_if<dashboard::RequestError>(&parsed))
      return error(res, e->status, e->message);
    if (run_id.empty()) return error(res, 503, "no run found on this domain and partition yet");
    const auto& body = std::get<dashboard::SwapBody>(parsed);
    const std::string asked =
        "swap to " + body.controller +
        (body.at_sample > 0 ? " at sample " + std::to_string(body.at_sample) : "") +
        (body.arm.empty() ? "" : " of arm " + body.arm);
    relay(res, asked, [&] {
      return orchestrator::request_swap(o_.dds, body.controller, body.arm, body.at_sample,
                                        o_.swap_timeout);
    });
  }

  void pause(const httplib::Request& req, httplib::Response& res) {
    if (!json_body(req, res)) return;
    dashboard::RunView view;
    const std::string run_id = run_view(view);
    const auto parsed = dashboard::parse_pause(req.body, view);
    if (const auto* e = std::get_if<dashboard::RequestError>(&parsed))
      return error(res, e->status, e->message);
    if (run_id.empty()) return error(res, 503, "no run found on this domain and partition yet");
    const auto at = std::get<dashboard::PauseBody>(parsed).at_sample;
    relay(res, "pause" + (at > 0 ? " before sample " + std::to_string(at) : std::string()),
          [&] { return orchestrator::request_pause(o_.dds, at, o_.swap_timeout); });
  }

  void resume(const httplib::Request& req, httplib::Response& res) {
    if (!json_body(req, res)) return;
    if (const auto e = dashboard::parse_resume(req.body)) return error(res, e->status, e->message);
    dashboard::RunView view;
    if (run_view(view).empty())
      return error(res, 503, "no run found on this domain and partition yet");
    relay(res, "resume", [&] { return orchestrator::request_resume(o_.dds, o_.swap_timeout); });
  }

  const DashboardOptions& o_;
  DashboardFeed& feed_;
  dashboard::ListenAddress listen_;
  std::string token_;
  int port_ = 0;
  std::map<std::string, StaticFile> files_;
  httplib::Server http_;
  std::atomic<int> clients_{0};
  std::mutex wake_mutex_;
  std::condition_variable wake_;
  std::atomic<bool> stopping_{false};  // set under wake_mutex_, so a waiting stream wakes
  std::mutex cache_mutex_;
  std::uint64_t fast_version_ = 0, slow_version_ = 0;
  std::string fast_text_, slow_text_;
  std::mutex request_mutex_;  ///< one request to the orchestrator at a time
};

}  // namespace

void DashboardOptions::validate() const {
  dds.network.validate();
  (void)dashboard::parse_listen(listen);
  const auto range = [](int v, int lo, int hi, const char* flag) {
    if (v < lo || v > hi)
      throw std::invalid_argument(std::string(flag) + " " + std::to_string(v) + " outside " +
                                  std::to_string(lo) + ".." + std::to_string(hi));
  };
  range(period_ms, 10, 100, "--period");
  range(slow_period_ms, period_ms, 10000, "--slow-period");
  range(max_clients, 1, 32, "--max-clients");
  if (swap_timeout.count() <= 0) throw std::invalid_argument("--swap-timeout must be > 0");
  model.validate();
}

int run_dashboard(const DashboardOptions& o) {
  o.validate();
  std::optional<config::Scenario> scenario;
  if (!o.scenario.empty()) scenario = config::load_scenario(o.scenario);
  DashboardFeed feed(o.dds, o.model, std::move(scenario));
  Server server(o, feed);
  return server.run();
}

}  // namespace cdlab::dashboard

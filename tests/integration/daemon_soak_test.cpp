// HTTP soak: a seeded, bounded stream of hostile and ordinary requests against one real qpriod, over
// raw sockets from several concurrent connections — valid and mutated JSON bodies, every method,
// paths with %2e%2e, %00 and 300-byte names, bad Content-Length, chunked bodies (good and broken),
// slow senders and truncated requests. Afterwards: no 5xx was answered, every 4xx carried the error
// shape, the daemon is alive, PRAGMA integrity_check is ok and every acknowledged cycle reads back.
// The count is QPRIO_SOAK_REQUESTS (default below); the seed is QPRIO_SOAK_SEED (default 20261215).
// ctest-label: slow
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/rl/rng.h"
#include "server/store/sqlite/connection.h"
#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;

namespace {

using namespace std::chrono_literals;

constexpr std::uint64_t kDefaultRequests = 20000;
constexpr std::uint64_t kDefaultSeed = 20261215;
constexpr int kConnections = 8;
constexpr const char* kToken = "soak-token";

std::uint64_t env_number(const char* name, std::uint64_t fallback) {
  const char* text = std::getenv(name);
  if (text == nullptr || *text == '\0') return fallback;
  return std::strtoull(text, nullptr, 10);
}

// One request as bytes on the wire, possibly in pieces sent with pauses (a slow sender).
struct WireRequest {
  std::vector<std::string> pieces;
  std::chrono::milliseconds pause{0};
  bool head = false;         // a HEAD answer has no body to check
  bool may_go_unanswered = false;  // truncated or broken framing: the server may just close
  std::string kind;          // for messages
};

struct WireResponse {
  bool answered = false;
  int status = 0;
  std::string body;
};

WireResponse exchange(int port, const WireRequest& request) {
  WireResponse response;
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return response;
  timeval timeout{15, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    ::close(fd);
    return response;
  }
  for (std::size_t i = 0; i < request.pieces.size(); ++i) {
    if (i > 0 && request.pause.count() > 0) std::this_thread::sleep_for(request.pause);
    const std::string& piece = request.pieces[i];
    std::size_t sent = 0;
    while (sent < piece.size()) {
      const ssize_t n = ::send(fd, piece.data() + sent, piece.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) break;  // the server refused early and closed: read what it said
      sent += static_cast<std::size_t>(n);
    }
    if (sent < piece.size()) break;
  }
  // A truncated request ends here. A complete one is not half-closed: the server would take the
  // FIN for a client that has gone and not answer (complete requests carry Connection: close).
  if (request.may_go_unanswered) ::shutdown(fd, SHUT_WR);
  // Exactly one final response: its head, then Content-Length bytes of body. (What a server might
  // send after it on this connection is not this request's answer.)
  std::string raw;
  char buffer[16384];
  std::optional<std::size_t> body_start;
  // Without Content-Length (httplib's refusal of an Expect: 100-continue request) the body ends
  // when the server closes.
  std::size_t body_length = std::string::npos;
  while (!body_start || body_length == std::string::npos || raw.size() < *body_start + body_length) {
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) break;
    raw.append(buffer, static_cast<std::size_t>(n));
    // An interim "100 Continue" (answering Expect) comes before the final response.
    while (raw.rfind("HTTP/1.1 1", 0) == 0 && raw.find("\r\n\r\n") != std::string::npos) {
      raw.erase(0, raw.find("\r\n\r\n") + 4);
    }
    const auto header_end = raw.find("\r\n\r\n");
    if (!body_start && header_end != std::string::npos) {
      body_start = header_end + 4;
      if (request.head) break;
      std::string head = raw.substr(0, header_end);
      for (auto& c : head) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      const auto at = head.find("\r\ncontent-length:");
      if (at != std::string::npos) body_length = std::strtoull(head.c_str() + at + 17, nullptr, 10);
    }
  }
  ::close(fd);
  if (!body_start || raw.rfind("HTTP/1.1 ", 0) != 0 || raw.size() < 12) return response;
  // Cut short: the server closed with our unread bytes still queued, and the reset discarded the
  // rest of its answer on the way (only requests that send more than they declare do that).
  if (!request.head && body_length != std::string::npos && raw.size() < *body_start + body_length) return response;
  response.answered = true;
  response.status = std::atoi(raw.c_str() + 9);
  if (!request.head) response.body = raw.substr(*body_start, body_length);
  return response;
}

bool is_error_shape(const std::string& body) {
  const json parsed = json::parse(body, nullptr, false);
  return parsed.is_object() && parsed.size() == 1 && parsed.contains("error") && parsed["error"].is_object() &&
         parsed["error"].contains("code") && parsed["error"]["code"].is_string() &&
         !parsed["error"]["code"].get<std::string>().empty() && parsed["error"].contains("message") &&
         parsed["error"]["message"].is_string();
}

class Generator {
 public:
  Generator(std::uint64_t seed, int connection) : rng_(seed * 131 + static_cast<std::uint64_t>(connection)), id_(connection) {}

  WireRequest next() {
    ++serial_;
    const std::uint64_t pick = rng_.below(100);
    WireRequest r;
    if (pick < 8) {
      r = post("valid-cycle", cycles_path(project()), valid_cycle().dump());
    } else if (pick < 13) {
      r = post("valid-prioritize", "/api/v1/projects/" + project() + "/prioritize", valid_prioritize().dump());
    } else if (pick < 35) {
      r = post("mutated-cycle", cycles_path(project()), mutate(valid_cycle().dump()));
    } else if (pick < 45) {
      r = post("mutated-prioritize", "/api/v1/projects/" + project() + "/prioritize", mutate(valid_prioritize().dump()));
    } else if (pick < 55) {
      r = post("hostile-cycle", cycles_path(project()), hostile_body());
    } else if (pick < 65) {
      r = simple(random_method(), hostile_path(), "hostile-path");
    } else if (pick < 72) {
      r = simple(random_method(), ordinary_path(), "method");
    } else if (pick < 82) {
      r = bad_length();
    } else if (pick < 90) {
      r = chunked();
    } else if (pick < 94) {
      r = malformed_head();
    } else if (pick < 97) {
      r = post("unauthorized", cycles_path(project()), valid_cycle().dump(), rng_.below(2) == 0 ? "" : "Bearer nope");
    } else {
      r = post("slow-valid-cycle", cycles_path(project()), valid_cycle().dump());
      split_slowly(r);
    }
    if (r.pieces.size() == 1 && rng_.below(40) == 0) split_slowly(r);
    return r;
  }

 private:
  // soakdel is the one project random DELETEs reach: its cycles are not checked afterwards.
  std::string project() {
    static const char* names[] = {"soak0", "soak1", "soak2", "soak3", "soakdel"};
    return names[rng_.below(5)];
  }
  static std::string cycles_path(const std::string& project) { return "/api/v1/projects/" + project + "/cycles"; }

  std::string test_name() { return std::string("t").append(std::to_string(rng_.below(40))); }

  json valid_cycle() {
    json results = json::array();
    const std::uint64_t n = 1 + rng_.below(8);
    for (std::uint64_t i = 0; i < n; ++i) {
      const std::uint64_t v = rng_.below(10);
      results.push_back({{"test", test_name()},
                         {"verdict", v < 6 ? "passed" : v < 8 ? "failed" : v < 9 ? "error" : "skipped"},
                         {"duration", static_cast<double>(rng_.below(100000)) / 1000.0}});
    }
    // Mostly fresh ids; sometimes one used before (a retry: 200 for the same content, 409 otherwise).
    const std::string cycle = rng_.below(10) == 0 && serial_ > 10
                                  ? std::string("c").append(std::to_string(id_)).append("-").append(std::to_string(rng_.below(serial_)))
                                  : std::string("c").append(std::to_string(id_)).append("-").append(std::to_string(serial_));
    return {{"cycle", cycle}, {"results", std::move(results)}};
  }

  json valid_prioritize() {
    json tests = json::array();
    const std::uint64_t n = rng_.below(12);
    for (std::uint64_t i = 0; i < n; ++i) tests.push_back(test_name());
    json body = {{"tests", std::move(tests)}};
    if (rng_.below(3) == 0) body["time_budget"] = static_cast<double>(rng_.below(50));
    if (rng_.below(8) == 0) body["cycle"] = std::string("p").append(std::to_string(id_)).append("-").append(std::to_string(serial_));
    return body;
  }

  std::string mutate(std::string text) {
    static const std::vector<std::string> tokens = {"1e308", "-1", "NaN", "null", "[]", "{}", "\"\"", "\"\\u0000\"",
                                                    "true", "1e-400", "99999999999999999999", "\"\\ud800\"", ",", ":",
                                                    "\"duration\"", "\"verdict\"", "\xff\xfe", "0.0", "[[[[[[[["};
    const std::uint64_t edits = 1 + rng_.below(4);
    for (std::uint64_t e = 0; e < edits && !text.empty(); ++e) {
      const std::size_t at = static_cast<std::size_t>(rng_.below(text.size()));
      switch (rng_.below(5)) {
        case 0: text[at] = static_cast<char>(rng_.below(256)); break;
        case 1: text.erase(at, 1 + rng_.below(8)); break;
        case 2: text.insert(at, tokens[rng_.below(tokens.size())]); break;
        case 3: text.insert(at, text.substr(at, rng_.below(20))); break;
        default: text.replace(at, 1 + rng_.below(6), tokens[rng_.below(tokens.size())]); break;
      }
    }
    return text;
  }

  std::string hostile_body() {
    const std::string long_name(300, 'x');
    switch (rng_.below(10)) {
      case 0: return R"({"cycle":"1","results":[{"test":"a","verdict":"failed","duration":1e308},{"test":"b","verdict":"passed","duration":1e308}]})";
      case 1: return R"({"cycle":"h","results":[{"test":"a","verdict":"passed","duration":-0.0}]})";
      case 2: return std::string(R"({"cycle":")").append(long_name).append(R"(","results":[{"test":"a","verdict":"passed","duration":1}]})");
      case 3: return std::string(R"({"cycle":"n)").append(std::to_string(serial_)).append(R"(","results":[{"test":")").append(long_name).append(R"(","verdict":"passed","duration":1}]})");
      case 4: return std::string(2000, '[') + std::string(2000, ']');
      case 5: return R"({"cycle":"x","results":[{"test":"a","verdict":"passed","duration":1,"features":{"f":1e309}}]})";
      case 6: return R"({"cycle":"\u0000","results":[{"test":"a\u0000b","verdict":"passed","duration":1}]})";
      case 7: return R"({"cycle":"y","results":[{"test":"a","verdict":"sometimes","duration":1}]})";
      case 8: return "";
      default: return std::string(R"({"cycle":"z","results":[)").append(std::string(500, ',')).append("]}");
    }
  }

  std::string random_method() {
    static const char* methods[] = {"GET", "POST", "PUT", "PATCH", "DELETE", "OPTIONS", "HEAD", "TRACE", "FOO", "get"};
    return methods[rng_.below(10)];
  }

  std::string ordinary_path() {
    static const char* paths[] = {"/healthz", "/readyz", "/metrics", "/api/v1/projects", "/api/v1/projects/soakdel",
                                  "/api/v1/projects/soak1/cycles", "/api/v1/projects/soak2/cycles/c1-1",
                                  "/api/v1/projects/soak3/prioritize", "/api/v1/projects/soak0/evaluation?limit=5",
                                  "/api/v1/benchmarks/taxi?episodes=10", "/api/v1/projects/soak1/prioritize?format=text"};
    return paths[rng_.below(11)];
  }

  std::string hostile_path() {
    const std::string long_name(300, 'n');
    static const char* fixed[] = {"/api/v1/projects/%2e%2e/cycles", "/api/v1/projects/..%2f..%2fetc/cycles",
                                  "/api/v1/projects/a%00b/cycles", "/api/v1/projects/soak0/cycles/%00",
                                  "/api/v1/projects/%2e%2e%2f%2e%2e/prioritize", "/api/v1/projects//cycles",
                                  "/api/v1/projects/soak0/cycles/", "/../../etc/passwd", "/api/v1/projects/%zz",
                                  "/api/v1/projects/soak0/evaluation?limit=-1",
                                  "/api/v1/projects/soak0/evaluation?limit=99999999999999999999",
                                  "/api/v1/projects/soak0/prioritize?time_budget=nan",
                                  "/api/v1/projects/soak0/prioritize?limit=1e3&format=xml",
                                  "/api/v1/benchmarks/taxi?episodes=-5&seed=x", "/api/v1/projects/%ff%fe/cycles",
                                  "/api/v1", "/api/v1/projects/soak0/cycles/c%2f1", "*"};
    switch (rng_.below(4)) {
      case 0: return "/api/v1/projects/" + long_name + "/cycles";
      case 1: return "/api/v1/projects/soak1/cycles/" + long_name;
      default: return fixed[rng_.below(std::size(fixed))];
    }
  }

  std::string headers(const std::string& auth) {
    std::string h = "Host: 127.0.0.1\r\nConnection: close\r\n";
    if (!auth.empty()) h.append("Authorization: ").append(auth).append("\r\n");
    return h;
  }
  std::string bearer() { return std::string("Bearer ") + kToken; }

  WireRequest post(const std::string& kind, const std::string& path, const std::string& body,
                   std::optional<std::string> auth = std::nullopt) {
    WireRequest r;
    r.kind = kind;
    const std::string expect = rng_.below(10) == 0 ? "Expect: 100-continue\r\n" : "";
    r.pieces.push_back("POST " + path + " HTTP/1.1\r\n" + headers(auth ? *auth : bearer()) + expect +
                       "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" +
                       body);
    return r;
  }

  WireRequest simple(const std::string& method, const std::string& path, const std::string& kind) {
    WireRequest r;
    r.kind = kind;
    r.head = method == "HEAD";
    std::string text = method + " " + path + " HTTP/1.1\r\n" + headers(bearer());
    // A body the taxi route takes as a short run, and the others refuse.
    if (method == "POST" || method == "PUT" || method == "PATCH") text += "Content-Length: 15\r\n\r\n{\"episodes\":10}";
    else text += "\r\n";
    r.pieces.push_back(std::move(text));
    return r;
  }

  WireRequest bad_length() {
    const std::string body = valid_cycle().dump();
    const std::string start = "POST " + cycles_path(project()) + " HTTP/1.1\r\n" + headers(bearer());
    WireRequest r;
    r.kind = "bad-content-length";
    switch (rng_.below(8)) {
      case 0: r.pieces.push_back(start + "Content-Length: abc\r\n\r\n" + body); break;
      case 1: r.pieces.push_back(start + "Content-Length: -1\r\n\r\n" + body); break;
      case 2: r.pieces.push_back(start + "Content-Length: 99999999999999999999999\r\n\r\n"); break;
      case 3: r.pieces.push_back(start + "Content-Length: 900000000\r\n\r\n"); break;  // above the limit: 413
      case 4:  // shorter than the body: the rest is left unread
        r.pieces.push_back(start + "Content-Length: " + std::to_string(body.size() / 2) + "\r\n\r\n" + body);
        r.may_go_unanswered = true;
        break;
      case 5:  // longer than the body, then the client stops sending
        r.pieces.push_back(start + "Content-Length: " + std::to_string(body.size() + 50) + "\r\n\r\n" + body);
        r.may_go_unanswered = true;
        break;
      case 6:
        r.pieces.push_back(start + "Content-Length: 5\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
        r.may_go_unanswered = true;
        break;
      default: r.pieces.push_back(start + "Content-Length: 1e3\r\n\r\n" + body); break;
    }
    return r;
  }

  WireRequest chunked() {
    const std::string body = rng_.below(2) == 0 ? valid_cycle().dump() : mutate(valid_cycle().dump());
    const std::string start = "POST " + cycles_path(project()) + " HTTP/1.1\r\n" + headers(bearer()) +
                              "Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n";
    auto hex = [](std::size_t n) {
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%zx", n);
      return std::string(buffer);
    };
    WireRequest r;
    r.kind = "chunked";
    std::string chunks;
    std::size_t at = 0;
    while (at < body.size()) {
      const std::size_t n = std::min<std::size_t>(body.size() - at, 1 + rng_.below(64));
      chunks += hex(n) + "\r\n" + body.substr(at, n) + "\r\n";
      at += n;
    }
    switch (rng_.below(5)) {
      case 0:  // broken chunk size
        r.pieces.push_back(start + "zz\r\n" + body + "\r\n0\r\n\r\n");
        r.may_go_unanswered = true;
        break;
      case 1:  // no terminating chunk
        r.pieces.push_back(start + chunks);
        r.may_go_unanswered = true;
        break;
      case 2:  // a chunk that claims more than it has
        r.pieces.push_back(start + "ffffff\r\n" + body + "\r\n0\r\n\r\n");
        r.may_go_unanswered = true;
        break;
      default:
        r.pieces.push_back(start + chunks + "0\r\n\r\n");
        break;
    }
    if (rng_.below(3) == 0) split_slowly(r);
    return r;
  }

  WireRequest malformed_head() {
    WireRequest r;
    r.kind = "malformed-head";
    switch (rng_.below(6)) {
      case 0: r.pieces.push_back("GARBAGE\r\n\r\n"); break;
      case 1: r.pieces.push_back("GET /healthz HTTP/9.9\r\n" + headers("") + "\r\n"); break;
      case 2: r.pieces.push_back("GET /healthz HTTP/1.1\r\nNoColonHere\r\n" + headers("") + "\r\n"); break;
      case 3: r.pieces.push_back("GET /" + std::string(20000, 'a') + " HTTP/1.1\r\n" + headers("") + "\r\n"); break;
      case 4: r.pieces.push_back("GET /healthz HTTP/1.1\r\nX-Big: " + std::string(20000, 'b') + "\r\n" + headers("") + "\r\n"); break;
      default: r.pieces.push_back("GET /healthz HTTP/1.1\r\n" + headers("")); r.may_go_unanswered = true; break;  // no blank line
    }
    r.may_go_unanswered = true;  // httplib may close on a request it cannot parse at all
    return r;
  }

  void split_slowly(WireRequest& r) {
    std::string all;
    for (const auto& p : r.pieces) all += p;
    r.pieces.clear();
    const std::size_t parts = 2 + rng_.below(4);
    std::size_t at = 0;
    for (std::size_t i = 0; i + 1 < parts && at < all.size(); ++i) {
      const std::size_t n = 1 + rng_.below(std::max<std::size_t>(1, (all.size() - at) / 2));
      r.pieces.push_back(all.substr(at, n));
      at += n;
    }
    if (at < all.size()) r.pieces.push_back(all.substr(at));
    r.pause = std::chrono::milliseconds(1 + rng_.below(15));
  }

  qprio::rl::Rng rng_;
  int id_;
  std::uint64_t serial_ = 0;
};

// A path segment percent-encoded (mutated bodies can make cycle ids with '/', '?', '%' or spaces).
std::string encoded(const std::string& segment) {
  std::string out;
  for (const unsigned char c : segment) {
    if (std::isalnum(c) != 0 || c == '-' || c == '_' || c == '.' || c == '~') {
      out.push_back(static_cast<char>(c));
    } else {
      char buffer[4];
      std::snprintf(buffer, sizeof buffer, "%%%02X", c);
      out += buffer;
    }
  }
  return out;
}

TEST(DaemonSoak, SeededHostileTrafficGetsNo5xxAndLosesNoAcknowledgedCycle) {
  const std::uint64_t requests = env_number("QPRIO_SOAK_REQUESTS", kDefaultRequests);
  const std::uint64_t seed = env_number("QPRIO_SOAK_SEED", kDefaultSeed);
  DaemonOptions options = DaemonOptions::with_args({"--max-body-bytes", "65536", "--read-timeout", "2",
                                                    "--threads", "16", "--log-level", "warn"});
  options.env = {{"QPRIO_TOKEN", kToken}};
  // The database on tmpfs when there is one: each acknowledged cycle is an fsync, and on a busy
  // disk thousands of them would make this a disk benchmark instead of an HTTP one.
  if (::access("/dev/shm", W_OK) == 0) {
    char pattern[] = "/dev/shm/qprio-soak-XXXXXX";
    if (::mkdtemp(pattern) != nullptr) {
      options.dir = pattern;
    }
  }
  struct RemoveDir {
    std::optional<std::filesystem::path> dir;
    ~RemoveDir() {
      std::error_code ignored;
      if (dir) std::filesystem::remove_all(*dir, ignored);
    }
  } remove_shm{options.dir};
  Daemon daemon(options);

  std::mutex mutex;
  std::map<std::pair<std::string, std::string>, json> acknowledged;  // (project, cycle) -> 201 body
  std::vector<std::string> problems;
  std::map<std::string, int> statuses;
  std::atomic<std::uint64_t> next{0};
  std::vector<std::thread> connections;
  for (int c = 0; c < kConnections; ++c) {
    connections.emplace_back([&, c] {
      Generator generator(seed, c);
      while (next.fetch_add(1) < requests) {
        const WireRequest request = generator.next();
        const WireResponse response = exchange(daemon.port(), request);
        std::string problem;
        if (!response.answered) {
          if (!request.may_go_unanswered) problem = "no answer";
        } else if (response.status >= 500) {
          problem = "status " + std::to_string(response.status);
        } else if (response.status >= 400 && !request.head && !is_error_shape(response.body)) {
          problem = "4xx without the error shape";
        }
        std::lock_guard lock(mutex);
        ++statuses[request.kind + " " + (response.answered ? std::to_string(response.status) : "-")];
        if (!problem.empty()) {
          if (problems.size() < 20) {
            std::string wire;
            for (const auto& p : request.pieces) wire += p;
            problems.push_back(problem + " for " + request.kind + ": " + wire.substr(0, 400) + " -> " +
                               response.body.substr(0, 300));
          } else {
            problems.emplace_back();
          }
        }
        if (response.answered && response.status == 201) {
          const json stored = json::parse(response.body, nullptr, false);
          if (stored.is_object() && stored.contains("project") && stored.contains("cycle")) {
            acknowledged[{stored["project"].get<std::string>(), stored["cycle"].get<std::string>()}] = stored;
          } else {
            problems.push_back("201 without project and cycle: " + response.body.substr(0, 300));
          }
        }
      }
    });
  }
  for (auto& t : connections) t.join();

  std::string summary;
  for (const auto& [key, count] : statuses) summary.append(key).append(": ").append(std::to_string(count)).append("\n");
  EXPECT_TRUE(problems.empty()) << problems.size() << " problems, first: " << problems.front() << "\n" << summary;
  ASSERT_TRUE(daemon.running()) << daemon.log();
  EXPECT_GT(acknowledged.size(), requests / 40) << summary;  // the stream did record cycles

  auto cli = daemon.client(kToken);
  auto health = cli.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  // Every acknowledged cycle reads back with the counts it was acknowledged with.
  std::size_t checked = 0;
  for (const auto& [key, stored] : acknowledged) {
    if (key.first == "soakdel") continue;  // deleted now and then on purpose
    auto res = cli.Get("/api/v1/projects/" + encoded(key.first) + "/cycles/" + encoded(key.second));
    ASSERT_TRUE(res) << key.first << "/" << key.second;
    ASSERT_EQ(res->status, 200) << key.first << "/" << key.second << " " << res->body;
    const json read = json::parse(res->body);
    EXPECT_EQ(read["tests"], stored["tests"]) << key.second;
    EXPECT_EQ(read["failures"], stored["failures"]) << key.second;
    EXPECT_EQ(read["model_version"], stored["model_version"]) << key.second;
    EXPECT_EQ(read["results"].size(), stored["tests"].get<std::size_t>()) << key.second;
    ++checked;
  }
  EXPECT_GT(checked, acknowledged.size() / 2);
  // The daemon's own count agrees: no 5xx of any route.
  auto metrics = cli.Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_EQ(metrics->body.find("status=\"5"), std::string::npos) << metrics->body;
  EXPECT_EQ(daemon.log().find("unhandled exception"), std::string::npos) << daemon.log().substr(0, 4000);

  ASSERT_EQ(daemon.stop(), 0) << daemon.log().substr(0, 4000);
  qprio::store::ConnectionOptions read_only;
  read_only.read_only = true;
  qprio::store::Connection db(daemon.db_path(), read_only);
  auto integrity = db.prepare("PRAGMA integrity_check");
  ASSERT_TRUE(integrity.step());
  EXPECT_EQ(integrity.column_text(0), "ok");
}

}  // namespace

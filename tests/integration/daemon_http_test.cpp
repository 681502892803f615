// The HTTP plumbing of a real qpriod: health, routing (404/405 with JSON bodies), metrics, start-up
// refusals, body limits, SIGTERM.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sqlite3.h>
#include <sys/socket.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <chrono>
#include <string>
#include <thread>

#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;
using qprio::testing::run_qpriod;

namespace {

json error_of(const httplib::Result& res) {
  EXPECT_TRUE(res);
  if (!res) return json();
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
  json body = json::parse(res->body);
  EXPECT_TRUE(body.contains("error")) << res->body;
  EXPECT_TRUE(body["error"]["code"].is_string()) << res->body;
  EXPECT_TRUE(body["error"]["message"].is_string()) << res->body;
  return body["error"];
}

}  // namespace

TEST(DaemonHttp, HealthzAnswersOk) {
  Daemon daemon;
  auto res = daemon.client().Get("/healthz");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(json::parse(res->body), json({{"status", "ok"}}));
}

TEST(DaemonHttp, ReadyzIs200WhenTheDatabaseAnswers) {
  Daemon daemon;
  auto res = daemon.client().Get("/readyz");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(json::parse(res->body), json({{"status", "ready"}}));
}

TEST(DaemonHttp, ReadyzIs503WhenTheDatabaseFileWasRemoved) {
  Daemon daemon;
  auto cli = daemon.client();
  ASSERT_EQ(cli.Get("/readyz")->status, 200);
  // The daemon still holds the unlinked inode: commits would succeed and vanish at exit.
  std::filesystem::remove(daemon.db_path());
  auto res = cli.Get("/readyz");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 503) << res->body;
  EXPECT_EQ(error_of(res)["code"], "not_ready");
  // Liveness is a different question: the process itself is fine.
  EXPECT_EQ(cli.Get("/healthz")->status, 200);
}

TEST(DaemonHttp, ReadyzIs503WhenTheDatabaseFileWasReplaced) {
  Daemon daemon;
  auto cli = daemon.client();
  ASSERT_EQ(cli.Get("/readyz")->status, 200);
  const auto copy = daemon.dir() / "other.db";
  std::filesystem::copy_file(daemon.db_path(), copy);
  std::filesystem::rename(copy, daemon.db_path());
  auto res = cli.Get("/readyz");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 503) << res->body;
  EXPECT_EQ(error_of(res)["code"], "not_ready");
  EXPECT_NE(daemon.log().find("replaced"), std::string::npos) << daemon.log();
}

TEST(DaemonHttp, UnknownRouteIs404WithJsonError) {
  Daemon daemon;
  auto cli = daemon.client();
  for (const char* path : {"/nope", "/api/v1", "/api/v1/projects/p/unknown", "/api/v1/projects/p/cycles/",
                           "/api/v2/projects", "/api/v1/benchmarks/other"}) {
    auto res = cli.Get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->status, 404) << path;
    EXPECT_EQ(error_of(res)["code"], "not_found") << path;
  }
}

TEST(DaemonHttp, WrongMethodIs405WithAllowHeader) {
  Daemon daemon;
  auto cli = daemon.client();
  auto res = cli.Get("/api/v1/projects/p/cycles");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 405);
  EXPECT_EQ(error_of(res)["code"], "method_not_allowed");
  EXPECT_EQ(res->get_header_value("Allow"), "POST");

  res = cli.Post("/healthz", "{}", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 405);
  EXPECT_EQ(error_of(res)["code"], "method_not_allowed");

  res = cli.Put("/api/v1/projects", "{}", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 405);

  res = cli.Delete("/api/v1/projects/p/evaluation");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 405);
}

// The value of the sample line that starts with `series` (name and labels), or -1 when absent.
double sample(const std::string& text, const std::string& series) {
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind(series + " ", 0) == 0) return std::stod(line.substr(series.size() + 1));
  }
  return -1;
}

TEST(DaemonHttp, MetricsCountRequestsByRouteAndStatus) {
  Daemon daemon;
  auto cli = daemon.client();
  // One connection: the server logs each request before it reads the next one from it, so the counts
  // below include every earlier request of this client (the harness's own probes used /healthz).
  cli.set_keep_alive(true);
  ASSERT_TRUE(cli.Get("/readyz"));
  ASSERT_TRUE(cli.Get("/readyz"));
  ASSERT_TRUE(cli.Get("/nope"));
  auto res = cli.Get("/metrics");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_NE(res->get_header_value("Content-Type").find("text/plain"), std::string::npos);
  const std::string& text = res->body;
  const std::string readyz_status = sample(text, "qpriod_http_requests_total{route=\"/readyz\",method=\"GET\",status=\"200\"}") > 0 ? "200" : "503";
  EXPECT_EQ(sample(text, "qpriod_http_requests_total{route=\"/readyz\",method=\"GET\",status=\"" + readyz_status + "\"}"), 2) << text;
  EXPECT_EQ(sample(text, "qpriod_http_requests_total{route=\"unmatched\",method=\"GET\",status=\"404\"}"), 1) << text;
  EXPECT_EQ(sample(text, "qpriod_http_request_duration_seconds_bucket{route=\"/readyz\",le=\"+Inf\"}"), 2) << text;
  EXPECT_EQ(sample(text, "qpriod_http_request_duration_seconds_count{route=\"/readyz\"}"), 2) << text;
  EXPECT_NE(text.find("# TYPE qpriod_cycles_ingested_total counter"), std::string::npos);
  EXPECT_NE(text.find("# TYPE qpriod_training_seconds histogram"), std::string::npos);
  EXPECT_NE(text.find("# TYPE qpriod_database_size_bytes gauge"), std::string::npos);
}

TEST(DaemonHttp, BodyOverTheLimitIs413BeforeItIsRead) {
  Daemon daemon(DaemonOptions::with_args({"--max-body-bytes", "1024"}));
  auto cli = daemon.client();
  const std::string big(64 * 1024, ' ');
  auto res = cli.Post("/api/v1/projects/p/cycles", big, "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 413);
  EXPECT_EQ(error_of(res)["code"], "payload_too_large");
  // Still serving afterwards, and nothing was written.
  auto health = daemon.client().Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  auto project = daemon.client().Get("/api/v1/projects/p");
  ASSERT_TRUE(project);
  EXPECT_EQ(project->status, 404);
}

TEST(DaemonHttp, ChunkedBodyOverTheLimitIs413) {
  Daemon daemon(DaemonOptions::with_args({"--max-body-bytes", "1024"}));
  // The whole request goes out in one send before the answer is read: a client writing chunk by chunk
  // races the server's close after its 413 (EPIPE or a reset on a later chunk, depending on load).
  std::string request = "POST /api/v1/projects/p/cycles HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                        "Transfer-Encoding: chunked\r\n\r\n";
  const std::string chunk(700, ' ');
  for (int i = 0; i < 4; ++i) request += "2bc\r\n" + chunk + "\r\n";
  request += "0\r\n\r\n";
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(daemon.port()));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::send(fd, request.data(), request.size(), MSG_NOSIGNAL), static_cast<ssize_t>(request.size()));
  timeval cap{30, 0};  // a safety net for a hung server
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &cap, sizeof cap);
  std::string answer;
  char buffer[4096];
  ssize_t n = 0;
  while ((n = ::recv(fd, buffer, sizeof buffer, 0)) > 0) {
    answer.append(buffer, static_cast<std::size_t>(n));
    const auto head_end = answer.find("\r\n\r\n");
    if (head_end == std::string::npos) continue;
    // Enough once the body announced by Content-Length is in.
    const auto length_at = answer.find("Content-Length: ");
    if (length_at != std::string::npos && length_at < head_end &&
        answer.size() >= head_end + 4 + std::stoul(answer.substr(length_at + 16))) {
      break;
    }
  }
  ::close(fd);
  ASSERT_EQ(answer.rfind("HTTP/1.1 413", 0), 0u) << answer;
  const auto head_end = answer.find("\r\n\r\n");
  ASSERT_NE(head_end, std::string::npos) << answer;
  const json body = json::parse(answer.substr(head_end + 4));
  EXPECT_EQ(body["error"]["code"], "payload_too_large") << answer;
  auto project = daemon.client().Get("/api/v1/projects/p");
  ASSERT_TRUE(project);
  EXPECT_EQ(project->status, 404);
}

// Found by the soak test: after a request line httplib cannot parse, it read the header lines that
// followed as further requests and answered each with another 400 on the same connection.
TEST(DaemonHttp, UnparsableRequestLineIsAnsweredWithConnectionClose) {
  Daemon daemon;
  for (const std::string request : {"FOO /healthz HTTP/1.1\r\nHost: x\r\nX-A: 1\r\n\r\n",
                                    "GARBAGE\r\nHost: x\r\n\r\n", "GET /healthz HTTP/9.9\r\nHost: x\r\n\r\n"}) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(daemon.port()));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    ASSERT_EQ(::send(fd, request.data(), request.size(), MSG_NOSIGNAL), static_cast<ssize_t>(request.size()));
    timeval cap{30, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &cap, sizeof cap);
    std::string answer;
    char buffer[4096];
    ssize_t n = 0;
    while (answer.find("}}") == std::string::npos && (n = ::recv(fd, buffer, sizeof buffer, 0)) > 0) {
      answer.append(buffer, static_cast<std::size_t>(n));
    }
    ::close(fd);
    ASSERT_EQ(answer.rfind("HTTP/1.1 400", 0), 0u) << request << answer;
    const auto head_end = answer.find("\r\n\r\n");
    ASSERT_NE(head_end, std::string::npos) << answer;
    EXPECT_NE(answer.substr(0, head_end).find("Connection: close"), std::string::npos) << request << answer;
    EXPECT_EQ(json::parse(answer.substr(head_end + 4))["error"]["code"], "invalid_request") << answer;
  }
  auto health = daemon.client().Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

TEST(DaemonHttp, TokenProtectsApiButNotHealth) {
  Daemon daemon(DaemonOptions::with_env({{"QPRIO_TOKEN", "s3cret-token"}}));
  auto anonymous = daemon.client();
  for (const char* path : {"/healthz", "/metrics"}) {
    auto res = anonymous.Get(path);
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << path;
  }
  auto res = anonymous.Get("/api/v1/projects");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);
  EXPECT_EQ(error_of(res)["code"], "unauthorized");

  res = daemon.client("wrong-token").Get("/api/v1/projects");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);

  res = daemon.client("s3cret-token-longer").Get("/api/v1/projects");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);

  res = daemon.client("s3cret-token").Get("/api/v1/projects");
  ASSERT_TRUE(res);
  EXPECT_NE(res->status, 401);
  // The token never appears in the log.
  EXPECT_EQ(daemon.log().find("s3cret-token"), std::string::npos);
}

TEST(DaemonHttp, TokenFromFile) {
  Daemon probe;  // only for a directory that outlives the second daemon's start
  const auto token_file = probe.dir() / "token";
  {
    std::ofstream(token_file) << "file-token\n";
  }
  Daemon daemon(DaemonOptions::with_args({"--token-file", token_file.string()}));
  auto res = daemon.client().Get("/api/v1/projects");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);
  res = daemon.client("file-token").Get("/api/v1/projects");
  ASSERT_TRUE(res);
  EXPECT_NE(res->status, 401);
}

TEST(DaemonHttp, RefusesNonLoopbackWithoutToken) {
  auto result = run_qpriod({"--listen", "0.0.0.0:0", "--db", "/nonexistent/never-created.db"});
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("without an API token"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("--allow-unauthenticated"), std::string::npos) << result.output;
}

TEST(DaemonHttp, RejectsMalformedListenAddress) {
  auto result = run_qpriod({"--listen", "localhost"});
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("--listen"), std::string::npos) << result.output;
}

TEST(DaemonHttp, HelpAndVersion) {
  auto help = run_qpriod({"--help"});
  EXPECT_EQ(help.exit_code, 0);
  for (const char* flag : {"--listen", "--db", "--threads", "--max-body-bytes", "--log-level", "--log-format",
                           "--token-file", "--allow-unauthenticated"}) {
    EXPECT_NE(help.output.find(flag), std::string::npos) << flag;
  }
  auto version = run_qpriod({"--version"});
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.output.rfind("qpriod ", 0), 0u) << version.output;
}

TEST(DaemonHttp, SigtermStopsCleanlyWithExitZero) {
  Daemon daemon;
  ASSERT_TRUE(daemon.client().Get("/healthz"));
  EXPECT_EQ(daemon.stop(), 0) << daemon.log();
  EXPECT_NE(daemon.log().find("stopped"), std::string::npos) << daemon.log();
}

TEST(DaemonHttp, JsonLogFormatWritesOneObjectPerLine) {
  Daemon daemon(DaemonOptions::with_args({"--log-format", "json"}));
  ASSERT_TRUE(daemon.client().Get("/healthz"));
  daemon.stop();
  std::istringstream lines(daemon.log());
  std::string line;
  bool saw_access = false;
  while (std::getline(lines, line)) {
    if (line.empty()) continue;
    json entry = json::parse(line);  // throws (fails the test) on a non-JSON line
    if (entry.value("msg", "") == "request" && entry.value("route", "") == "/healthz") {
      saw_access = true;
      EXPECT_EQ(entry["method"], "GET");
      EXPECT_EQ(entry["status"], 200);
      EXPECT_TRUE(entry["ms"].is_number());
      EXPECT_TRUE(entry.contains("project"));
    }
  }
  EXPECT_TRUE(saw_access) << daemon.log();
}

TEST(DaemonHttp, SlowClientIsDroppedAfterTheReadTimeout) {
  Daemon daemon(DaemonOptions::with_args({"--read-timeout", "1", "--threads", "2"}));
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(daemon.port()));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  // Headers promise a body that never comes.
  const std::string partial = "POST /api/v1/projects/p/cycles HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n{";
  ASSERT_EQ(::send(fd, partial.data(), partial.size(), 0), static_cast<ssize_t>(partial.size()));
  // Other clients are served meanwhile.
  auto health = daemon.client().Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  // The server gives up on the silent client and closes the connection (whatever it answers first).
  timeval cap{30, 0};  // a safety net for a hung server, far above the 1 s timeout
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &cap, sizeof cap);
  char buffer[4096];
  ssize_t n = 0;
  bool closed = false;
  while ((n = ::recv(fd, buffer, sizeof buffer, 0)) > 0) {
  }
  closed = n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
  ::close(fd);
  EXPECT_TRUE(closed) << "the server kept a silent client's connection open";
  // Nothing was written for the abandoned request.
  auto res = daemon.client().Get("/api/v1/projects/p");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
}

TEST(DaemonHttp, RefusesAFileThatIsNotADatabase) {
  Daemon probe;
  const auto junk = probe.dir() / "junk.db";
  {
    std::ofstream(junk) << std::string(8192, 'x');
  }
  auto result = run_qpriod({"--db", junk.string(), "--listen", "127.0.0.1:0"});
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_NE(result.output.find("not a SQLite database"), std::string::npos) << result.output;
}

TEST(DaemonHttp, RefusesADatabaseNewerThanTheBinary) {
  Daemon daemon;
  ASSERT_EQ(daemon.stop(), 0);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(daemon.db_path().c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "PRAGMA user_version = 999", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  auto result = run_qpriod({"--db", daemon.db_path().string(), "--listen", "127.0.0.1:0"});
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_NE(result.output.find("newer"), std::string::npos) << result.output;
}

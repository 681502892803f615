// The qprio CLI as CI runs it, when qpriod is down, slow, failing or answering nonsense: prioritize
// prints the given order and exits 0, record warns and exits 0, and --strict turns both into failures.
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/temp_dir.h"
#include "tests/support/cli_run.h"
#include "tests/support/paths.h"
#include "tests/support/run_command.h"

namespace {

namespace fs = std::filesystem;
using qprio::testing::CliRun;

using qprio::testing::TempDir;

CliRun qprio(const std::vector<std::string>& args, const std::string& stdin_text = {},
             const std::vector<std::string>& env = {}) {
  return qprio::testing::run_qprio(args, stdin_text, env);
}

// A loopback port that refuses connections for as long as this test executable runs: a socket bound
// to it but never listening. Holding the socket keeps any other process from binding the port, so the
// number cannot be reused by a server between the lookup and the test's connection (binding, closing
// and handing out the number could be).
class RefusingPort {
 public:
  RefusingPort() : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    if (fd_ < 0) throw std::runtime_error("socket() failed");
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    socklen_t len = sizeof addr;
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
      ::close(fd_);
      throw std::runtime_error("cannot bind a loopback port");
    }
    port_ = ntohs(addr.sin_port);
  }
  ~RefusingPort() { ::close(fd_); }
  RefusingPort(const RefusingPort&) = delete;
  RefusingPort& operator=(const RefusingPort&) = delete;
  int port() const noexcept { return port_; }

 private:
  int fd_;
  int port_ = 0;
};

int closed_port() {
  static const RefusingPort refusing;
  return refusing.port();
}

// A stand-in server for failure injection (qpriod itself never misbehaves on purpose).
class MisbehavingServer {
 public:
  explicit MisbehavingServer(std::function<void(const httplib::Request&, httplib::Response&)> handler) {
    server_.Post(".*", handler);
    server_.Get(".*", handler);
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    while (!server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~MisbehavingServer() {
    server_.stop();
    thread_.join();
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }

 private:
  httplib::Server server_;
  std::thread thread_;
  int port_ = 0;
};

const std::string kTests = "b.second\na.first\nc.third\n";

TEST(PrioritizeFallback, ServerDownPrintsInputOrderWarnsAndExitsZero) {
  const std::string url = "http://127.0.0.1:" + std::to_string(closed_port());
  const CliRun run = qprio({"prioritize", "--server", url, "--project", "demo", "--tests-from", "-"}, kTests);
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out, kTests);
  EXPECT_NE(run.err.find("warning"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find(url), std::string::npos) << run.err;
}

TEST(PrioritizeFallback, ServerDownWithStrictFails) {
  const std::string url = "http://127.0.0.1:" + std::to_string(closed_port());
  const CliRun run = qprio({"prioritize", "--strict", "--server", url, "--project", "demo", "--tests-from", "-"}, kTests);
  EXPECT_NE(run.exit_code, 0);
  EXPECT_EQ(run.out, "");
  EXPECT_NE(run.err.find("error"), std::string::npos) << run.err;
}

TEST(PrioritizeFallback, ServerDownWithoutListSelectsEverything) {
  const std::string url = "http://127.0.0.1:" + std::to_string(closed_port());
  const CliRun run = qprio({"prioritize", "--server", url, "--project", "demo", "--format", "gtest-filter"});
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_EQ(run.out, "*\n");  // an empty --gtest_filter would run no test at all
  EXPECT_NE(run.err.find("warning"), std::string::npos);
}

TEST(PrioritizeFallback, FallbackUsesTheRequestedFormat) {
  const std::string url = "http://127.0.0.1:" + std::to_string(closed_port());
  const CliRun regex = qprio({"prioritize", "--server", url, "--project", "demo", "--tests-from", "-", "--format",
                           "ctest-regex"}, kTests);
  EXPECT_EQ(regex.exit_code, 0);
  EXPECT_EQ(regex.out, "^(b\\.second|a\\.first|c\\.third)$\n");
  const CliRun json = qprio({"prioritize", "--server", url, "--project", "demo", "--tests-from", "-", "--format",
                          "json"}, kTests);
  EXPECT_EQ(json.exit_code, 0);
  const auto parsed = nlohmann::json::parse(json.out);
  EXPECT_EQ(parsed["order"], nlohmann::json({"b.second", "a.first", "c.third"}));
  EXPECT_EQ(parsed["fallback"], true);
}

TEST(PrioritizeFallback, SlowServerTimesOut) {
  std::atomic<bool> release{false};
  MisbehavingServer slow([&](const httplib::Request&, httplib::Response& res) {
    for (int i = 0; i < 500 && !release; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    res.set_content(R"({"order":["a.first","b.second","c.third"]})", "application/json");
  });
  const CliRun run = qprio({"prioritize", "--server", slow.url(), "--project", "demo", "--tests-from", "-",
                         "--timeout", "0.2"}, kTests);
  release = true;
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_EQ(run.out, kTests);  // the late answer is not used
  EXPECT_NE(run.err.find("warning"), std::string::npos) << run.err;
}

TEST(PrioritizeFallback, ErrorAnswerIsReportedWithItsCode) {
  MisbehavingServer failing([](const httplib::Request&, httplib::Response& res) {
    res.status = 500;
    res.set_content(R"({"error":{"code":"internal","message":"disk full"}})", "application/json");
  });
  const CliRun run = qprio({"prioritize", "--server", failing.url(), "--project", "demo", "--tests-from", "-"}, kTests);
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_EQ(run.out, kTests);
  EXPECT_NE(run.err.find("500"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("disk full"), std::string::npos) << run.err;
}

TEST(PrioritizeFallback, AnswerThatDropsATestIsNotTrusted) {
  MisbehavingServer wrong([](const httplib::Request&, httplib::Response& res) {
    res.set_content(R"({"order":["a.first","b.second"]})", "application/json");
  });
  const CliRun run = qprio({"prioritize", "--server", wrong.url(), "--project", "demo", "--tests-from", "-"}, kTests);
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_EQ(run.out, kTests);
  EXPECT_NE(run.err.find("permutation"), std::string::npos) << run.err;
}

TEST(PrioritizeFallback, NoServerConfiguredStillPrintsTheList) {
  const CliRun run = qprio({"prioritize", "--project", "demo", "--tests-from", "-"}, kTests);
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_EQ(run.out, kTests);
  EXPECT_NE(run.err.find("QPRIO_SERVER"), std::string::npos) << run.err;
}

TEST(PrioritizeUsage, BadFormatAndBudgetAreUsageErrors) {
  EXPECT_EQ(qprio({"prioritize", "--format", "xml"}).exit_code, 2);
  EXPECT_EQ(qprio({"prioritize", "--time-budget", "soon"}).exit_code, 2);
  EXPECT_EQ(qprio({"prioritize", "--id-format", "junit"}).exit_code, 2);
  const CliRun missing = qprio({"prioritize", "--tests-from", "/nonexistent/tests.txt"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("/nonexistent/tests.txt"), std::string::npos);
}

TEST(RecordFallback, ServerDownWarnsAndExitsZero) {
  const std::string url = "http://127.0.0.1:" + std::to_string(closed_port());
  const std::string report = (qprio::testing::fixtures_dir() / "junit" / "gtest.xml").string();
  const CliRun run = qprio({"record", "--server", url, "--project", "demo", "--cycle", "1", report});
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_NE(run.err.find("warning"), std::string::npos) << run.err;
  const CliRun strict = qprio({"record", "--strict", "--server", url, "--project", "demo", "--cycle", "1", report});
  EXPECT_NE(strict.exit_code, 0);
}

TEST(RecordReports, MalformedXmlIsNamedAndTheRestIsStillSent) {
  std::atomic<int> posts{0};
  std::string body;
  MisbehavingServer sink([&](const httplib::Request& req, httplib::Response& res) {
    ++posts;
    body = req.body;
    res.status = 201;
    res.set_content(R"({"project":"demo","cycle":"7","tests":9,"failures":2,"model_version":1})", "application/json");
  });
  const fs::path dir = qprio::testing::fixtures_dir() / "junit";
  const CliRun run = qprio({"record", "--server", sink.url(), "--project", "demo", "--cycle", "7",
                         (dir / "malformed.xml").string(), (dir / "gtest.xml").string()});
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("malformed.xml"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("line"), std::string::npos) << run.err;
  EXPECT_EQ(posts.load(), 1);
  EXPECT_NE(body.find("MathTest.Divides"), std::string::npos);
  EXPECT_NE(run.out.find("recorded 9 tests (2 failures)"), std::string::npos) << run.out;  // the daemon's counts
  EXPECT_NE(run.out.find("cycle 7"), std::string::npos) << run.out;
}

TEST(RecordReports, MalformedXmlWithStrictFailsAndSendsNothing) {
  std::atomic<int> posts{0};
  MisbehavingServer sink([&](const httplib::Request&, httplib::Response& res) {
    ++posts;
    res.status = 201;
    res.set_content("{}", "application/json");
  });
  const fs::path dir = qprio::testing::fixtures_dir() / "junit";
  const CliRun run = qprio({"record", "--strict", "--server", sink.url(), "--project", "demo", "--cycle", "7",
                         (dir / "malformed.xml").string(), (dir / "gtest.xml").string()});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(posts.load(), 0);
  EXPECT_NE(run.err.find("malformed.xml"), std::string::npos) << run.err;
}

// A directory below a REPORT argument that cannot be read. As root (CI containers) permissions do
// not stop reads, so the CLI runs as nobody there.
CliRun record_as_unprivileged(const std::vector<std::string>& args) {
  std::vector<std::string> argv;
  if (::geteuid() == 0) argv = {"setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"};
  argv.push_back(qprio::testing::qprio_binary().string());
  argv.insert(argv.end(), args.begin(), args.end());
  const auto run = qprio::testing::run_command(argv);
  return CliRun{run.exit_code, run.out, run.err};
}

TEST(RecordReports, DirectoryWalkErrorSendsNothingSoTheRetryIsNotAConflict) {
  std::atomic<int> posts{0};
  MisbehavingServer sink([&](const httplib::Request&, httplib::Response& res) {
    ++posts;
    res.status = 201;
    res.set_content(R"({"tests":1,"failures":0,"model_version":1})", "application/json");
  });
  TempDir tmp;
  const fs::path reports = tmp.path() / "reports";
  fs::create_directories(reports / "locked");
  const auto readable = fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                        fs::perms::others_exec;
  fs::permissions(tmp.path(), readable);
  fs::permissions(reports, readable);
  fs::copy_file(qprio::testing::fixtures_dir() / "junit" / "gtest.xml", reports / "a.xml");
  fs::copy_file(qprio::testing::fixtures_dir() / "junit" / "ctest.xml", reports / "locked" / "b.xml");
  fs::permissions(reports / "locked", fs::perms::none);
  for (const std::string& argument : {reports.string(), reports.string() + "/**/*.xml", reports.string() + "/*/*.xml"}) {
    const CliRun run =
        record_as_unprivileged({"record", "--server", sink.url(), "--project", "demo", "--cycle", "3", argument});
    EXPECT_EQ(run.exit_code, 0) << argument << "\n" << run.err;
    EXPECT_NE(run.err.find("locked"), std::string::npos) << argument << "\n" << run.err;
    EXPECT_NE(run.err.find("nothing sent"), std::string::npos) << argument << "\n" << run.err;
    const CliRun strict = record_as_unprivileged(
        {"record", "--strict", "--server", sink.url(), "--project", "demo", "--cycle", "3", argument});
    EXPECT_EQ(strict.exit_code, 1) << argument << "\n" << strict.err;
  }
  EXPECT_EQ(posts.load(), 0);  // no partial cycle: the complete one can still be recorded as cycle 3
  fs::permissions(reports / "locked", readable);
  const CliRun complete = record_as_unprivileged(
      {"record", "--strict", "--server", sink.url(), "--project", "demo", "--cycle", "3", reports.string()});
  EXPECT_EQ(complete.exit_code, 0) << complete.err;
  EXPECT_EQ(posts.load(), 1);
}

TEST(RecordReports, UnreadableTimeIsWarnedAndTheCycleStillSent) {
  std::atomic<int> posts{0};
  std::string body;
  MisbehavingServer sink([&](const httplib::Request& req, httplib::Response& res) {
    ++posts;
    body = req.body;
    res.status = 201;
    res.set_content(R"({"tests":2,"failures":0,"model_version":1})", "application/json");
  });
  TempDir tmp;
  const fs::path report = tmp.file("times.xml");
  std::ofstream(report) << "<testsuite><testcase classname=\"S\" name=\"a\" time=\"1,5\"/>"
                           "<testcase classname=\"S\" name=\"b\" time=\"fast\"/></testsuite>";
  const CliRun run = qprio({"record", "--server", sink.url(), "--project", "demo", "--cycle", "4", report.string()});
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(posts.load(), 1);
  EXPECT_NE(run.err.find("time=\"fast\""), std::string::npos) << run.err;
  const auto posted = nlohmann::json::parse(body);
  ASSERT_EQ(posted["results"].size(), 2u);
  EXPECT_DOUBLE_EQ(posted["results"][0]["duration"].get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(posted["results"][1]["duration"].get<double>(), 0.0);
}

TEST(RecordReports, MissingFileIsNamed) {
  MisbehavingServer sink([](const httplib::Request&, httplib::Response& res) {
    res.status = 201;
    res.set_content("{}", "application/json");
  });
  const CliRun run = qprio({"record", "--server", sink.url(), "--project", "demo", "--cycle", "8",
                         "/nonexistent/report.xml"});
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_NE(run.err.find("/nonexistent/report.xml"), std::string::npos) << run.err;
  const CliRun strict = qprio({"record", "--strict", "--server", sink.url(), "--project", "demo", "--cycle", "8",
                            "/nonexistent/report.xml"});
  EXPECT_EQ(strict.exit_code, 1);
}

TEST(RecordReports, ConflictIsAWarningUnlessStrict) {
  MisbehavingServer conflict([](const httplib::Request&, httplib::Response& res) {
    res.status = 409;
    res.set_content(R"({"error":{"code":"conflict","message":"cycle 5 was recorded with other results"}})",
                    "application/json");
  });
  const std::string report = (qprio::testing::fixtures_dir() / "junit" / "ctest.xml").string();
  const CliRun run = qprio({"record", "--server", conflict.url(), "--project", "demo", "--cycle", "5", report});
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_NE(run.err.find("409"), std::string::npos) << run.err;
  EXPECT_NE(qprio({"record", "--strict", "--server", conflict.url(), "--project", "demo", "--cycle", "5", report})
                .exit_code,
            0);
}

TEST(RecordReports, SendsTheTokenUnderTheUrlPrefix) {
  std::string auth, path;
  MisbehavingServer sink([&](const httplib::Request& req, httplib::Response& res) {
    auth = req.get_header_value("Authorization");
    path = req.path;
    res.status = 201;
    res.set_content(R"({"model_version":3})", "application/json");
  });
  const std::string report = (qprio::testing::fixtures_dir() / "junit" / "ctest.xml").string();
  const CliRun run = qprio({"record", "--server", sink.url() + "/qprio/", "--project", "my.proj", "--token", "s3cret",
                         "--cycle", "9", report});
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(auth, "Bearer s3cret");
  EXPECT_EQ(path, "/qprio/api/v1/projects/my.proj/cycles");
  EXPECT_NE(run.out.find("model version 3"), std::string::npos) << run.out;
}

TEST(RecordReports, ServerProjectAndTokenFromTheEnvironment) {
  std::string auth, path;
  MisbehavingServer sink([&](const httplib::Request& req, httplib::Response& res) {
    auth = req.get_header_value("Authorization");
    path = req.path;
    res.status = 201;
    res.set_content(R"({"model_version":1})", "application/json");
  });
  const std::string report = (qprio::testing::fixtures_dir() / "junit" / "ctest.xml").string();
  const CliRun run = qprio({"record", "--cycle", "10", report}, {},
                        {"QPRIO_SERVER=" + sink.url(), "QPRIO_PROJECT=envproj", "QPRIO_TOKEN=fromenv"});
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(auth, "Bearer fromenv");
  EXPECT_EQ(path, "/api/v1/projects/envproj/cycles");
}

}  // namespace

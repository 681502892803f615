// scale_bench: qpriod's cost curves, measured as a CI fleet sees them. A real qpriod process (the built
// binary) on a temporary SQLite database, a C++ client over real HTTP on loopback, every request on a new
// connection (separate CI jobs do not share one), the daemon's CPU and memory read from /proc.
//
// Two curves:
//  - tests per cycle (default 1,000 / 10,000 / 100,000): POST cycle and prioritize p50/p99, daemon CPU ms
//    per request, peak RSS (VmHWM) and RSS after the cycles (steady), database bytes per stored result.
//    A fresh daemon per size, so each peak belongs to its size.
//  - projects of 1,000 tests (default 1 / 100 / 1,000 / 10,000): RSS once every project's model is in the
//    cache, prioritize latency cold (first request after a restart, model loaded from the store) and warm.
//
// --write-bodies DIR N: writes the bodies of the size curve's N-test run instead (cycle-0.json ... and
// prioritize.json, byte for byte what the curve posts), so a profiler can replay them against one qpriod
// (bench/callgrind_requests.sh).
//
// Output: one JSON object on stdout (bench/plot_scale.py draws it), a readable table on stderr.
// Single-threaded client; not run by ctest.
#include <httplib.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/rl/rng.h"
#include "core/util/percentile.h"

#ifndef QPRIOD_BINARY
#error "QPRIOD_BINARY must name the qpriod executable"
#endif

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) { return std::chrono::duration<double, std::milli>(Clock::now() - start).count(); }

// A qpriod child process on its own temporary directory; SIGTERM and removal on destruction.
class QpriodProcess {
 public:
  QpriodProcess(std::filesystem::path dir, std::vector<std::string> extra_args) : dir_(std::move(dir)), extra_(std::move(extra_args)) {
    start();
  }
  ~QpriodProcess() { stop(); }
  QpriodProcess(const QpriodProcess&) = delete;
  QpriodProcess& operator=(const QpriodProcess&) = delete;

  void restart() {
    stop();
    start();
  }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  std::filesystem::path db() const { return dir_ / "scale.db"; }

  // Bytes of the database file and its WAL.
  std::uintmax_t db_bytes() const {
    std::uintmax_t total = 0;
    for (const char* suffix : {"", "-wal"}) {
      std::error_code ec;
      const auto size = std::filesystem::file_size(db().string() + suffix, ec);
      if (!ec) total += size;
    }
    return total;
  }

  // VmRSS / VmHWM of the daemon in MiB.
  double rss_mib() const { return status_kib("VmRSS:") / 1024.0; }
  double peak_rss_mib() const { return status_kib("VmHWM:") / 1024.0; }

  // User + system CPU seconds the daemon has used.
  double cpu_seconds() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/stat");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto close = text.rfind(')');
    if (close == std::string::npos) throw std::runtime_error("cannot read /proc/<pid>/stat");
    std::istringstream fields(text.substr(close + 2));
    std::string field;
    double utime = 0, stime = 0;
    for (int k = 3; fields >> field; ++k) {
      if (k == 14) utime = std::stod(field);
      if (k == 15) {
        stime = std::stod(field);
        break;
      }
    }
    return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
  }

 private:
  double status_kib(const std::string& key) const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    for (std::string line; std::getline(in, line);)
      if (line.rfind(key, 0) == 0) return std::stod(line.substr(key.size()));
    throw std::runtime_error("no " + key + " in /proc/<pid>/status");
  }

  void start() {
    const auto port_file = dir_ / "port";
    std::filesystem::remove(port_file);
    std::vector<std::string> args = {QPRIOD_BINARY, "--listen", "127.0.0.1:0", "--db", db().string(),
                                     "--port-file", port_file.string(), "--log-level", "warn"};
    args.insert(args.end(), extra_.begin(), extra_.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string log = (dir_ / "qpriod.log").string();
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      FILE* out = std::freopen(log.c_str(), "a", stderr);
      if (out == nullptr) _exit(127);
      execv(argv[0], argv.data());
      _exit(127);
    }
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while (Clock::now() < deadline) {
      std::ifstream in(port_file);
      if (in >> port_ && port_ > 0) return;
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) throw std::runtime_error("qpriod exited at start; see " + log);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    throw std::runtime_error("qpriod did not start in 60 s");
  }

  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    port_ = 0;
  }

  std::filesystem::path dir_;
  std::vector<std::string> extra_;
  pid_t pid_ = -1;
  int port_ = 0;
};

std::string test_name(int k) {
  return std::string("org.example.module").append(std::to_string(k % 37)).append(".Test").append(std::to_string(k));
}

// A cycle of n tests, about 2% failing on a fragile subset, stable durations (the daemon_bench shape).
std::string cycle_body(const std::string& id, int n, qprio::rl::Rng& rng) {
  json results = json::array();
  for (int k = 0; k < n; ++k) {
    const bool fragile = k % 50 == 3;
    const bool failed = fragile ? rng.uniform() < 0.5 : rng.uniform() < 0.005;
    results.push_back({{"test", test_name(k)}, {"verdict", failed ? "failed" : "passed"},
                       {"duration", 0.05 + static_cast<double>(k % 97) / 10.0}});
  }
  return json{{"cycle", id}, {"results", std::move(results)}}.dump();
}

std::string prioritize_body(int n) {
  json tests = json::array();
  for (int k = 0; k < n; ++k) tests.push_back(test_name(k));
  return json{{"tests", std::move(tests)}}.dump();
}

// One request on a new connection; returns the wall time in ms, throws on a transport error or status.
double timed_post(int port, const std::string& path, const std::string& body, int expect_status) {
  httplib::Client cli("127.0.0.1", port);
  cli.set_tcp_nodelay(true);
  cli.set_read_timeout(std::chrono::seconds(300));
  cli.set_write_timeout(std::chrono::seconds(300));
  const auto start = Clock::now();
  auto res = cli.Post(path, body, "application/json");
  const double ms = ms_since(start);
  if (!res) throw std::runtime_error("POST " + path + ": " + httplib::to_string(res.error()));
  if (res->status != expect_status)
    throw std::runtime_error("POST " + path + ": status " + std::to_string(res->status) + ": " + res->body.substr(0, 300));
  return ms;
}

json percentiles(const std::vector<double>& ms) {
  return {{"p50_ms", qprio::util::percentile(ms, 0.5)}, {"p99_ms", qprio::util::percentile(ms, 0.99)}};
}

struct Options {
  std::vector<int> sizes = {1000, 10000, 100000};
  std::vector<int> project_counts = {1, 100, 1000, 10000};
  int cycles = 5;
  int prioritize_requests = 20;
  std::vector<std::string> qpriod_args;
  std::optional<std::filesystem::path> bodies_dir;  // --write-bodies: write, do not measure
  int bodies_tests = 100000;
};

// The bodies size_curve posts for n tests, written to files.
void write_bodies(const std::filesystem::path& dir, int n, const Options& o) {
  std::filesystem::create_directories(dir);
  qprio::rl::Rng rng(7);  // the same stream as size_curve's
  for (int c = 0; c < o.cycles; ++c)
    std::ofstream(dir / ("cycle-" + std::to_string(c) + ".json"), std::ios::binary)
        << cycle_body(std::string("c").append(std::to_string(c)), n, rng);
  std::ofstream(dir / "prioritize.json", std::ios::binary) << prioritize_body(n);
}

json size_curve(const std::filesystem::path& root, const Options& o) {
  json rows = json::array();
  for (int n : o.sizes) {
    const auto dir = root / ("size-" + std::to_string(n));
    std::filesystem::create_directories(dir);
    QpriodProcess daemon(dir, o.qpriod_args);
    const std::string path = "/api/v1/projects/scale/cycles";
    qprio::rl::Rng rng(7);
    std::vector<double> post_ms;
    double post_cpu = 0;
    for (int c = 0; c < o.cycles; ++c) {
      const std::string body = cycle_body(std::string("c").append(std::to_string(c)), n, rng);
      const double cpu0 = daemon.cpu_seconds();
      post_ms.push_back(timed_post(daemon.port(), path, body, 201));
      post_cpu += daemon.cpu_seconds() - cpu0;
    }
    const std::string body = prioritize_body(n);
    std::vector<double> prio_ms;
    const double cpu0 = daemon.cpu_seconds();
    for (int r = 0; r < o.prioritize_requests; ++r)
      prio_ms.push_back(timed_post(daemon.port(), "/api/v1/projects/scale/prioritize", body, 200));
    const double prio_cpu = daemon.cpu_seconds() - cpu0;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    json row = {{"tests", n},
                {"post", percentiles(post_ms)},
                {"post_cpu_ms", post_cpu * 1e3 / o.cycles},
                {"prioritize", percentiles(prio_ms)},
                {"prioritize_cpu_ms", prio_cpu * 1e3 / o.prioritize_requests},
                {"peak_rss_mib", daemon.peak_rss_mib()},
                {"steady_rss_mib", daemon.rss_mib()},
                {"db_bytes_per_result", static_cast<double>(daemon.db_bytes()) / (static_cast<double>(n) * o.cycles)}};
    std::cerr << "tests " << n << ": POST p50 " << row["post"]["p50_ms"] << " ms, prioritize p50 " << row["prioritize"]["p50_ms"]
              << " ms, peak RSS " << row["peak_rss_mib"] << " MiB, steady " << row["steady_rss_mib"] << " MiB\n";
    rows.push_back(std::move(row));
  }
  return rows;
}

json project_curve(const std::filesystem::path& root, const Options& o) {
  constexpr int kTests = 1000;
  json rows = json::array();
  const std::string prio_body = prioritize_body(kTests);
  for (int projects : o.project_counts) {
    const auto dir = root / ("projects-" + std::to_string(projects));
    std::filesystem::create_directories(dir);
    QpriodProcess daemon(dir, o.qpriod_args);
    qprio::rl::Rng rng(11);
    const std::string body = cycle_body("c0", kTests, rng);  // the same cycle for every project
    auto project_path = [](int p, const char* what) { return std::string("/api/v1/projects/p").append(std::to_string(p)).append(what); };
    for (int p = 0; p < projects; ++p) timed_post(daemon.port(), project_path(p, "/cycles"), body, 201);
    daemon.restart();  // empty cache: every first prioritize loads its model from the store
    std::vector<double> cold, warm;
    for (int p = 0; p < projects; ++p) cold.push_back(timed_post(daemon.port(), project_path(p, "/prioritize"), prio_body, 200));
    const int warm_count = std::min(projects, 200);
    for (int p = 0; p < warm_count; ++p) warm.push_back(timed_post(daemon.port(), project_path(p, "/prioritize"), prio_body, 200));
    json row = {{"projects", projects},
                {"tests_per_project", kTests},
                {"cold_prioritize", percentiles(cold)},
                {"warm_prioritize", percentiles(warm)},
                {"rss_mib", daemon.rss_mib()},
                {"peak_rss_mib", daemon.peak_rss_mib()}};
    std::cerr << "projects " << projects << ": RSS " << row["rss_mib"] << " MiB, cold p50 " << row["cold_prioritize"]["p50_ms"]
              << " ms, warm p50 " << row["warm_prioritize"]["p50_ms"] << " ms\n";
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<int> int_list(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(std::stoi(item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--sizes") o.sizes = int_list(value());
    else if (arg == "--projects") o.project_counts = int_list(value());
    else if (arg == "--cycles") o.cycles = std::stoi(value());
    else if (arg == "--prioritize-requests") o.prioritize_requests = std::stoi(value());
    else if (arg == "--qpriod-arg") o.qpriod_args.push_back(value());
    else if (arg == "--write-bodies") {
      o.bodies_dir = value();
      o.bodies_tests = std::stoi(value());
    } else {
      std::cerr << "usage: scale_bench [--sizes 1000,10000,100000] [--projects 1,100,1000,10000] [--cycles 5]\n"
                   "                   [--prioritize-requests 20] [--qpriod-arg ARG]... | --write-bodies DIR N\n";
      return arg == "--help" ? 0 : 2;
    }
  }
  if (o.bodies_dir) {
    write_bodies(*o.bodies_dir, o.bodies_tests, o);
    return 0;
  }
  std::string pattern = (std::filesystem::temp_directory_path() / "qprio-scale-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    std::cerr << "mkdtemp failed\n";
    return 1;
  }
  const std::filesystem::path root = pattern;
  int status = 0;
  try {
    json out = {{"qpriod", QPRIOD_BINARY}, {"cycles_per_size", o.cycles}, {"new_connection_per_request", true}};
    out["sizes"] = size_curve(root, o);
    out["projects"] = project_curve(root, o);
    std::cout << out.dump(2) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "scale_bench: " << e.what() << "\n";
    status = 1;
  }
  std::error_code ec;
  std::filesystem::remove_all(root, ec);
  return status;
}

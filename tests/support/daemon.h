// Daemon: a real qpriod process for tests, on 127.0.0.1 with a kernel-chosen port and a database in a
// temporary directory that is removed afterwards (SQLite), or a fresh database of the test process's
// PostgreSQL cluster (DaemonBackend::postgres; several daemons on one `db` are replicas). Stop with
// SIGTERM, kill -9, restart on the same db. DaemonBackendTest runs a suite on both backends.
// Not thread-safe: one test thread drives it (clients from other threads may talk to base_url()). The child
// dies with the thread that started it (PR_SET_PDEATHSIG), so start and restart it from the test's thread.
#pragma once

#include <gtest/gtest.h>
#include <httplib.h>
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace qprio::testing {

enum class DaemonBackend { sqlite, postgres };

struct DaemonOptions {
  DaemonBackend backend = DaemonBackend::sqlite;
  // The --db to use instead of a fresh one: another daemon's db() makes this daemon its replica.
  std::optional<std::string> db;
  std::vector<std::string> extra_args;                       // appended to qpriod's command line
  std::vector<std::pair<std::string, std::string>> env;      // set in the child (e.g. QPRIO_TOKEN)
  std::optional<std::filesystem::path> dir;  // reuse this directory (not removed) instead of a new temp one
  std::chrono::milliseconds start_timeout{20000};

  // Shorthands for the common cases (designated initializers would warn about the other fields).
  static DaemonOptions with_args(std::vector<std::string> args) {
    DaemonOptions o;
    o.extra_args = std::move(args);
    return o;
  }
  static DaemonOptions with_env(std::vector<std::pair<std::string, std::string>> env) {
    DaemonOptions o;
    o.env = std::move(env);
    return o;
  }
  static DaemonOptions on(DaemonBackend backend) {
    DaemonOptions o;
    o.backend = backend;
    return o;
  }
  // Another replica of `db` (a PostgreSQL URI).
  static DaemonOptions replica_of(const std::string& db) {
    DaemonOptions o;
    o.backend = DaemonBackend::postgres;
    o.db = db;
    return o;
  }
};

class Daemon {
 public:
  // Starts qpriod and waits until /healthz answers 200; throws std::runtime_error (with the daemon's
  // log) when it exits or does not come up in time.
  explicit Daemon(DaemonOptions options = {});
  ~Daemon();  // SIGTERM (kill -9 after 10 s), then removes the temporary directory it created
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  int port() const noexcept { return port_; }
  std::string host() const { return "127.0.0.1"; }
  std::string base_url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  // A client for this daemon with short timeouts; adds the bearer token when one is given.
  httplib::Client client(const std::string& token = {}) const;

  std::filesystem::path dir() const { return dir_; }
  std::filesystem::path db_path() const { return dir_ / "qprio.db"; }  // the SQLite file (sqlite backend)
  std::string db() const { return options_.db.value_or(db_path().string()); }  // what --db is
  std::string log() const;  // everything the daemon wrote to stdout/stderr so far
  pid_t pid() const noexcept { return pid_; }
  bool running();

  // SIGTERM and wait; returns the exit status (128+signal when killed by a signal).
  int stop(std::chrono::milliseconds timeout = std::chrono::milliseconds(10000));
  // SIGKILL and reap: no chance to flush or close anything.
  void kill9();
  // Starts again on the same database (and the same port when it is still free).
  void restart();

 private:
  void start(int port);
  int wait_exit(std::chrono::milliseconds timeout);

  DaemonOptions options_;
  std::filesystem::path dir_;
  bool owns_dir_ = false;
  pid_t pid_ = -1;
  int port_ = 0;
  int launches_ = 0;
};

// The value of the unlabelled sample `name` (e.g. "qpriod_projects_cached") in the daemon's /metrics;
// a test failure, and -1, when /metrics does not answer 200 or has no such sample.
double metric_value(httplib::Client& cli, const std::string& name);

// A suite that runs each of its tests against a daemon on SQLite and on PostgreSQL.
class DaemonBackendTest : public ::testing::TestWithParam<DaemonBackend> {
 protected:
  DaemonOptions options(DaemonOptions base = {}) const {
    base.backend = GetParam();
    return base;
  }
};

inline std::string daemon_backend_label(const ::testing::TestParamInfo<DaemonBackend>& info) {
  return info.param == DaemonBackend::sqlite ? "sqlite" : "postgres";
}

#define INSTANTIATE_DAEMON_BACKENDS(suite)                                                                           \
  INSTANTIATE_TEST_SUITE_P(Backends, suite,                                                                          \
                           ::testing::Values(::qprio::testing::DaemonBackend::sqlite,                               \
                                             ::qprio::testing::DaemonBackend::postgres),                            \
                           ::qprio::testing::daemon_backend_label)

struct ProcessResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr, interleaved
};

// Runs qpriod with `args` until it exits (for start-up refusals, --help, --version); kills it after
// `timeout` and reports exit_code -1 then.
ProcessResult run_qpriod(const std::vector<std::string>& args,
                         const std::vector<std::pair<std::string, std::string>>& env = {},
                         std::chrono::milliseconds timeout = std::chrono::milliseconds(10000));

}  // namespace qprio::testing

// InProcessDaemon: a qpriod serving on 127.0.0.1 (kernel-chosen port) inside the benchmark process, on a
// SQLite database in a temporary directory removed at exit (synchronous=FULL, as shipped) or on the
// database a --db string names (a PostgreSQL URI: several InProcessDaemons on one are replicas, each
// with its own pools and model cache), and a keep-alive loopback client for it. Start and stop from
// one thread; clients may be used from any thread.
#pragma once

#include <httplib.h>
#include <stdlib.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include "server/runtime/config.h"
#include "server/runtime/daemon.h"
#include "server/runtime/logging.h"

namespace qprio::bench {

class InProcessDaemon {
 public:
  explicit InProcessDaemon(const std::string& db = {}) {
    std::string pattern = (std::filesystem::temp_directory_path() / "qpriod-bench-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = pattern;
    config_.host = "127.0.0.1";
    config_.port = 0;
    config_.db_path = db.empty() ? (dir_ / "bench.db").string() : db;
    // QPRIO_BENCH_LOG=debug logs each cycle's stage timings (evaluate_ms, train_ms, commit_ms) and each
    // request's, as JSON lines on stderr: where a benchmark's milliseconds go, without a profiler.
    const char* level = std::getenv("QPRIO_BENCH_LOG");
    config_.log_level = level != nullptr ? level : "warn";
    // Once per process: a second daemon (a replica) shares the logger.
    static const bool logging_configured = [level] {
      server::configure_logging(level != nullptr ? "json" : "text", level != nullptr ? level : "warn");
      return true;
    }();
    (void)logging_configured;
    app_ = std::make_unique<server::Daemon>(config_);
    port_ = app_->bind();
    thread_ = std::thread([this] { app_->serve(); });
    while (!app_->serving()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~InProcessDaemon() {
    app_->stop();
    thread_.join();
    app_.reset();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  InProcessDaemon(const InProcessDaemon&) = delete;
  InProcessDaemon& operator=(const InProcessDaemon&) = delete;

  int port() const { return port_; }
  const std::filesystem::path& dir() const { return dir_; }

  httplib::Client client() const {
    httplib::Client cli("127.0.0.1", port_);
    cli.set_keep_alive(true);
    // Without it Nagle holds the body back until the server's delayed ACK: +40 ms per request.
    cli.set_tcp_nodelay(true);
    cli.set_read_timeout(std::chrono::seconds(120));
    return cli;
  }

 private:
  std::filesystem::path dir_;
  server::Config config_;
  std::unique_ptr<server::Daemon> app_;
  std::thread thread_;
  int port_ = 0;
};

}  // namespace qprio::bench

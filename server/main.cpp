// qpriod entry point: configuration, logging, the store, the HTTP server, graceful stop on SIGTERM/SIGINT.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string_view>

#include "server/commands/backup_command.h"
#include "server/runtime/build_info.h"
#include "server/commands/copy_command.h"
#include "server/runtime/config.h"
#include "server/runtime/daemon.h"
#include "server/runtime/heap_policy.h"
#include "server/runtime/logging.h"
#include "server/runtime/metrics.h"
#include "server/runtime/signals.h"
#include "server/store/store.h"

namespace {

// Written to a temporary name and renamed, so a reader never sees a partial port number.
void write_port_file(const std::string& path, int port) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << port << "\n";
    if (!out) throw std::runtime_error("cannot write --port-file " + path);
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace qprio::server;
  // `qpriod backup ...` works on a database file and never starts the daemon.
  if (argc >= 2 && std::string_view(argv[1]) == "backup") return run_backup_command(argc - 1, argv + 1);
  // `qpriod copy ...` copies one database into another (SQLite <-> PostgreSQL), without a daemon.
  if (argc >= 2 && std::string_view(argv[1]) == "copy") return run_copy_command(argc - 1, argv + 1);
  const ConfigOutcome parsed = parse_config(argc, argv);
  if (!parsed.config) {
    (parsed.exit_code == 0 ? std::cout : std::cerr) << parsed.message;
    return parsed.exit_code;
  }
  const Config& config = *parsed.config;
  configure_heap(config.heap_retain_mib << 20);  // glibc's thresholds, before any thread allocates
  configure_logging(config.log_format, config.log_level);

  // Before any thread exists, so every thread inherits the blocked signal mask.
  std::atomic<Daemon*> app_ptr{nullptr};
  StopSignals signals([&app_ptr](int sig) {
    Daemon* app = app_ptr.load();
    if (app == nullptr || !app->serving()) return false;
    log_event(spdlog::level::info, "stopping", {{"signal", sig == SIGTERM ? "SIGTERM" : "SIGINT"}});
    app->stop();
    return true;
  });

  try {
    auto daemon = std::make_unique<Daemon>(config);
    Daemon& app = *daemon;
    const int port = app.bind();
    log_event(spdlog::level::info, "starting",
              {{"version", std::string(version())},
               {"listen", config.host + ":" + std::to_string(port)},
               {"db", qprio::store::redacted_db(config.db_path)},
               {"backend", qprio::store::is_postgres_uri(config.db_path) ? "postgres" : "sqlite"},
               {"threads", config.threads},
               {"max_body_bytes", config.max_body_bytes},
               {"read_timeout_s", config.read_timeout_seconds},
               {"write_timeout_s", config.write_timeout_seconds},
               {"retain_cycles", config.retain_cycles},
               {"log_level", config.log_level},
               {"log_format", config.log_format},
               {"token", config.token ? "configured" : "none"},
               {"allow_unauthenticated", config.allow_unauthenticated}});
    if (!config.port_file.empty()) write_port_file(config.port_file, port);
    log_event(spdlog::level::info, "listening on " + config.host + ":" + std::to_string(port));
    app_ptr = &app;
    app.serve();
    app_ptr = nullptr;
    daemon.reset();  // closes the database before we report a clean stop
    log_event(spdlog::level::info, "stopped");
    spdlog::default_logger()->flush();
    return 0;
  } catch (const std::exception& e) {
    log_event(spdlog::level::critical, "cannot start", {{"error", e.what()}});
    spdlog::default_logger()->flush();
    return 1;
  }
}

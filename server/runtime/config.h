// Config: how qpriod is started (listen address, database, token, limits, logging), from flags and env.
// Built once in main before any thread starts; read-only afterwards, safe to share.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace qprio::server {

struct Config {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0 asks the kernel for a free port (tests)
  std::string db_path = "./qprio.db";
  int threads = 16;
  std::size_t max_body_bytes = 32u * 1024u * 1024u;
  std::string log_level = "info";
  std::string log_format = "text";  // text | json
  std::optional<std::string> token;  // never logged
  bool allow_unauthenticated = false;
  std::string port_file;  // when set, the bound port is written there once listening
  int read_timeout_seconds = 10;
  int write_timeout_seconds = 10;
  // Bound of the in-memory model cache in MiB (least recently used projects are evicted); 0 = unbounded.
  std::size_t cache_mib = 512;
  // Raw results are kept for each project's newest this-many cycles; 0 keeps everything.
  std::uint64_t retain_cycles = 2000;
  // Threads that serve requests with large bodies, one at a time each (server/http/large_request_lane.h).
  int large_request_threads = 1;
  // Free heap kept for the next large request, in MiB; more is handed back to the kernel (server/runtime/heap_policy.h).
  std::size_t heap_retain_mib = 256;
  // Every Nth cycle of a project selects every test, for projects without a full_every setting
  // (PUT .../settings) and requests without "full_every"; 0: never.
  std::uint64_t full_every = 0;
};

// What parse_config decided: run with the config, or exit now with a status (help, version, bad input).
struct ConfigOutcome {
  std::optional<Config> config;
  int exit_code = 0;
  std::string message;  // printed by main: to stdout for help/version, stderr otherwise
};

ConfigOutcome parse_config(int argc, char** argv);

// True for 127.0.0.0/8, ::1 and localhost: addresses only this machine can reach.
bool is_loopback_host(const std::string& host);

// "HOST:PORT" or "[v6]:PORT" -> host, port; nullopt when malformed.
std::optional<std::pair<std::string, int>> split_listen_address(const std::string& address);

}  // namespace qprio::server

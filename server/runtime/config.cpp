#include "server/runtime/config.h"

#include <CLI/CLI.hpp>

#include <charconv>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "server/runtime/build_info.h"

namespace qprio::server {

std::optional<std::pair<std::string, int>> split_listen_address(const std::string& address) {
  std::string host;
  std::string port_text;
  if (!address.empty() && address.front() == '[') {
    const auto close = address.find(']');
    if (close == std::string::npos || close + 1 >= address.size() || address[close + 1] != ':') return std::nullopt;
    host = address.substr(1, close - 1);
    port_text = address.substr(close + 2);
  } else {
    const auto colon = address.rfind(':');
    if (colon == std::string::npos) return std::nullopt;
    host = address.substr(0, colon);
    port_text = address.substr(colon + 1);
    // An IPv6 host must be bracketed ("[::1]:8080"): without brackets its own colons are ambiguous.
    if (host.find(':') != std::string::npos) return std::nullopt;
  }
  if (host.empty() || port_text.empty()) return std::nullopt;
  int port = -1;
  const auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc() || end != port_text.data() + port_text.size() || port < 0 || port > 65535) {
    return std::nullopt;
  }
  return std::make_pair(host, port);
}

bool is_loopback_host(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  // 127.0.0.0/8 written as a dotted quad.
  if (host.rfind("127.", 0) != 0) return false;
  int dots = 0;
  for (char c : host) {
    if (c == '.') {
      ++dots;
    } else if (c < '0' || c > '9') {
      return false;
    }
  }
  return dots == 3;
}

namespace {

std::string trim_line_end(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  return s;
}

std::optional<std::string> read_token_file(const std::string& path, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot read --token-file " + path;
    return std::nullopt;
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string token = trim_line_end(buffer.str());
  if (token.empty()) {
    error = "--token-file " + path + " is empty";
    return std::nullopt;
  }
  return token;
}

}  // namespace

namespace {

// The flags' values that are not Config fields as they are (a port and host in one flag, a file to read).
struct RawFlags {
  std::string listen;
  std::string token_file;
  std::size_t max_body = 0;
};

// Every flag: name, target, help, environment variable, bounds. A repeated flag takes its last value, so
// wrappers can append overrides to a base command line.
void add_flags(CLI::App& app, Config& config, RawFlags& raw) {
  app.set_version_flag("--version", std::string("qpriod ") + std::string(version()));
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.add_option("--listen", raw.listen, "HOST:PORT to listen on (port 0: any free port)")
      ->envname("QPRIO_LISTEN")
      ->capture_default_str();
  app.add_option("--db", config.db_path,
                 "SQLite database file, or a PostgreSQL URI (postgresql://user@host:5432/qprio?sslmode=...; "
                 "the password may come from PGPASSWORD or ~/.pgpass) shared by any number of replicas")->envname("QPRIO_DB")->capture_default_str();
  app.add_option("--threads", config.threads, "HTTP worker threads")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--max-body-bytes", raw.max_body, "largest accepted request body (413 above)")
      ->check(CLI::Range(static_cast<std::size_t>(1), static_cast<std::size_t>(1) << 32))
      ->capture_default_str();
  app.add_option("--log-level", config.log_level, "trace|debug|info|warn|error|critical|off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  app.add_option("--log-format", config.log_format, "text|json")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  app.add_option("--token-file", raw.token_file, "file holding the API token (else QPRIO_TOKEN)");
  app.add_flag("--allow-unauthenticated", config.allow_unauthenticated,
               "allow a non-loopback listen address without a token");
  app.add_option("--port-file", config.port_file, "write the bound port to this file once listening");
  app.add_option("--cache-mib", config.cache_mib,
                 "memory bound of the model cache in MiB; least recently used projects are evicted (0: no bound)")
      ->envname("QPRIO_CACHE_MIB")
      ->check(CLI::Range(static_cast<std::size_t>(0), static_cast<std::size_t>(1) << 30))
      ->capture_default_str();
  app.add_option("--read-timeout", config.read_timeout_seconds, "seconds a client may stay silent mid-request")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--write-timeout", config.write_timeout_seconds, "seconds a client may stall a response")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--retain-cycles", config.retain_cycles,
                 "keep raw results of each project's newest N cycles, prune older ones (0: keep everything)")
      ->envname("QPRIO_RETAIN_CYCLES")
      ->check(CLI::Range(static_cast<std::uint64_t>(0), static_cast<std::uint64_t>(1) << 40))
      ->capture_default_str();
  app.add_option("--full-every", config.full_every,
                 "every Nth cycle of a project selects every test (a full run), unless the project's settings or the"
                 " request say otherwise (0: never)")
      ->check(CLI::Range(static_cast<std::uint64_t>(0), static_cast<std::uint64_t>(100000)))
      ->capture_default_str();
  app.add_option("--large-request-threads", config.large_request_threads,
                 "threads serving requests with bodies of 256 KiB or more (about 3,000 tests), one at a time each;"
                 " each keeps the memory such a request needs warm (more: large requests in parallel, more memory)")
      ->envname("QPRIO_LARGE_REQUEST_THREADS")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--heap-retain-mib", config.heap_retain_mib,
                 "free heap kept for the next large request, in MiB; beyond it free memory goes back to the kernel")
      ->envname("QPRIO_HEAP_RETAIN_MIB")
      ->check(CLI::Range(static_cast<std::size_t>(0), static_cast<std::size_t>(2047)))
      ->capture_default_str();
  app.footer("Subcommand:\n  qpriod backup --db PATH --to FILE   consistent online copy of the database, checked\n"
             "  qpriod backup --check FILE          check a backup before restoring it\n"
             "  qpriod copy --from SRC --to DST     copy a database into an empty one (SQLite <-> PostgreSQL)\n"
             "  (qpriod backup --help, qpriod copy --help for details)");
}

ConfigOutcome refuse(std::string message) {
  ConfigOutcome outcome;
  outcome.exit_code = 2;
  outcome.message = "qpriod: " + std::move(message) + "\n";
  return outcome;
}

// The parsed flags checked and turned into the config: the listen address, the token, the rule that a
// non-loopback address needs one.
ConfigOutcome finish_config(Config config, const RawFlags& raw) {
  config.max_body_bytes = raw.max_body;
  const auto address = split_listen_address(raw.listen);
  if (!address) return refuse("--listen must be HOST:PORT with a port in 0..65535, got '" + raw.listen + "'");
  config.host = address->first;
  config.port = address->second;
  if (!raw.token_file.empty()) {
    std::string error;
    config.token = read_token_file(raw.token_file, error);
    if (!config.token) return refuse(error);
  } else if (const char* env = std::getenv("QPRIO_TOKEN"); env != nullptr && *env != '\0') {
    config.token = std::string(env);
  }
  if (!config.token && !config.allow_unauthenticated && !is_loopback_host(config.host)) {
    return refuse("refusing to listen on " + config.host +
                  " without an API token: anyone who can reach that address could write to and "
                  "delete every project. Set QPRIO_TOKEN or --token-file, listen on 127.0.0.1, or "
                  "pass --allow-unauthenticated if a proxy in front authenticates.");
  }
  ConfigOutcome outcome;
  outcome.config = std::move(config);
  return outcome;
}

}  // namespace

ConfigOutcome parse_config(int argc, char** argv) {
  Config config;
  CLI::App app{"qpriod: the qprio daemon (CI test prioritization over HTTP)"};
  RawFlags raw{config.host + ":" + std::to_string(config.port), {}, config.max_body_bytes};
  add_flags(app, config, raw);
  ConfigOutcome outcome;
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    outcome.message = app.help();
    return outcome;
  } catch (const CLI::CallForVersion&) {
    outcome.message = std::string("qpriod ") + std::string(version()) + "\n";
    return outcome;
  } catch (const CLI::ParseError& e) {
    return refuse(e.what());
  }
  return finish_config(std::move(config), raw);
}

}  // namespace qprio::server

#include "server/runtime/logging.h"

#include <spdlog/sinks/stdout_sinks.h>

#include <atomic>

namespace qprio::server {

namespace {
std::atomic<bool> g_json{false};

bool needs_quotes(const std::string& s) {
  if (s.empty()) return true;
  for (char c : s) {
    if (c == ' ' || c == '"' || c == '=' || static_cast<unsigned char>(c) < 0x20) return true;
  }
  return false;
}
}  // namespace

bool configure_logging(std::string_view format, std::string_view level) {
  const auto parsed = spdlog::level::from_str(std::string(level));
  if (parsed == spdlog::level::off && level != "off") return false;
  auto logger = spdlog::stderr_logger_mt("qpriod");
  spdlog::set_default_logger(logger);
  g_json = format == "json";
  if (g_json) {
    logger->set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%eZ","level":"%l",%v})", spdlog::pattern_time_type::utc);
  } else {
    logger->set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %l %v", spdlog::pattern_time_type::utc);
  }
  logger->set_level(parsed);
  // Errors must reach the log even if the process dies right after.
  logger->flush_on(spdlog::level::warn);
  return true;
}

std::string render_log_line(bool json, std::string_view message, std::initializer_list<LogField> fields) {
  std::string out;
  if (json) {
    out += "\"msg\":";
    out += nlohmann::json(std::string(message)).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    for (const auto& [key, value] : fields) {
      out += ",\"";
      out += key;
      out += "\":";
      out += value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    }
    return out;
  }
  out += message;
  for (const auto& [key, value] : fields) {
    out += ' ';
    out += key;
    out += '=';
    if (value.is_string()) {
      const auto& s = value.get_ref<const std::string&>();
      out += needs_quotes(s) ? value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) : s;
    } else {
      out += value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    }
  }
  return out;
}

void log_event(spdlog::level::level_enum level, std::string_view message, std::initializer_list<LogField> fields) {
  auto logger = spdlog::default_logger_raw();
  if (!logger->should_log(level)) return;
  logger->log(level, "{}", render_log_line(g_json.load(std::memory_order_relaxed), message, fields));
}

}  // namespace qprio::server

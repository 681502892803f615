// Structured logging for qpriod: one spdlog logger on stderr, text (`msg key=value`) or JSON lines.
// Configure once in main before threads start; log_event may then be called from any thread.
#pragma once

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>

namespace qprio::server {

using LogField = std::pair<std::string_view, nlohmann::json>;

// format: "text" or "json"; level: spdlog level name. Returns false on an unknown level.
bool configure_logging(std::string_view format, std::string_view level);

void log_event(spdlog::level::level_enum level, std::string_view message,
               std::initializer_list<LogField> fields = {});

// Renders message and fields the way the configured format wants them (exposed for tests).
std::string render_log_line(bool json, std::string_view message, std::initializer_list<LogField> fields);

}  // namespace qprio::server

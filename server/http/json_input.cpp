#include "server/http/json_input.h"

#include <string>

#include "server/http/api_error.h"
#include "server/http/json_string_state.h"
#include "server/http/json_syntax.h"

namespace qprio::server {

std::optional<std::size_t> find_excess_depth(std::string_view text, std::size_t max_depth) noexcept {
  std::size_t depth = 0;
  JsonStringState strings;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (strings.inside(c)) continue;
    if (c == '[' || c == '{') {
      if (++depth > max_depth) return i;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return std::nullopt;
}

nlohmann::json parse_json_body(std::string_view body) {
  if (const auto at = find_excess_depth(body, kMaxJsonDepth)) {
    throw ApiError(400, std::string(error_code::invalid_json),
                   // 1-based, as nlohmann reports syntax errors, so both messages count the same way.
                   "malformed JSON at byte " + std::to_string(*at + 1) + ": " + depth_reason());
  }
  try {
    return nlohmann::json::parse(body.begin(), body.end());
  } catch (const nlohmann::json::parse_error& e) {
    // e.what() reads "[json.exception.parse_error.101] parse error at line 1, column 7: ...";
    // keep the human part after the id and lead with the byte offset clients can seek to.
    std::string detail = e.what();
    if (const auto pos = detail.find("] "); pos != std::string::npos) detail = detail.substr(pos + 2);
    throw ApiError(400, std::string(error_code::invalid_json),
                   "malformed JSON at byte " + std::to_string(e.byte) + ": " + detail);
  } catch (const nlohmann::json::exception& e) {
    // out_of_range 406: a number too large for a double ("1e999"); no byte position is reported.
    std::string detail = e.what();
    if (const auto pos = detail.find("] "); pos != std::string::npos) detail = detail.substr(pos + 2);
    throw ApiError(400, std::string(error_code::invalid_json), "malformed JSON: " + detail);
  }
}

}  // namespace qprio::server

#include "server/http/json_input.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>

#include "server/http/api_error.h"
#include "server/http/json_text.h"
#include "server/service/validation.h"

namespace qprio::server {

std::optional<std::size_t> find_excess_depth(std::string_view text, std::size_t max_depth) noexcept {
  std::size_t depth = 0;
  bool in_string = false;
  bool escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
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
                   "malformed JSON at byte " + std::to_string(*at + 1) + ": nested deeper than " +
                       std::to_string(kMaxJsonDepth) + " levels");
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

void JsonScanner::skip_whitespace() noexcept {
  while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\n' || *p_ == '\r')) ++p_;
}

bool JsonScanner::consume(char c) noexcept {
  skip_whitespace();
  if (p_ == end_ || *p_ != c) return false;
  ++p_;
  return true;
}

bool JsonScanner::at_end() noexcept {
  skip_whitespace();
  return p_ == end_;
}

bool JsonScanner::string(std::string& out) {
  std::string_view view;
  if (!string(view, out)) return false;
  if (view.data() != out.data() || view.size() != out.size()) out.assign(view);
  return true;
}

bool JsonScanner::string(std::string_view& out, std::string& scratch) {
  if (!consume('"')) return false;
  // Bytes the loop must look at: the closing quote, escapes, control bytes and >= 0x80 (UTF-8 to check).
  static constexpr auto kNotPlain = [] {
    std::array<bool, 256> not_plain{};
    for (int c = 0; c < 0x20; ++c) not_plain[c] = true;
    for (int c = 0x80; c < 0x100; ++c) not_plain[c] = true;
    not_plain['"'] = not_plain['\\'] = true;
    return not_plain;
  }();
  bool high = false;     // a byte >= 0x80: the text must be checked as UTF-8
  bool escaped = false;  // an escape was decoded: the string is in `scratch`
  const char* const start = p_;
  const char* run = p_;  // the plain bytes since the last escape
  while (p_ < end_) {
    // Eight plain bytes at a time (no control byte, quote, backslash or byte >= 0x80 among them).
    while (end_ - p_ >= 8) {
      std::uint64_t w;
      std::memcpy(&w, p_, 8);
      if (!plain_json_word(w)) break;
      p_ += 8;
    }
    // Then byte by byte up to the byte that needs a look (words are tried again only after it).
    while (p_ < end_ && !kNotPlain[static_cast<unsigned char>(*p_)]) ++p_;
    if (p_ == end_) break;
    const auto c = static_cast<unsigned char>(*p_);
    if (c == '"') {
      if (escaped) {
        scratch.append(run, p_);
        out = scratch;
      } else {
        out = std::string_view(start, static_cast<std::size_t>(p_ - start));
      }
      ++p_;
      return !high || valid_utf8(out);
    }
    if (c < 0x20) return false;  // nlohmann refuses raw control bytes in strings
    if (c == '\\') {
      if (!std::exchange(escaped, true)) scratch.clear();
      scratch.append(run, p_);
      if (++p_ == end_) return false;
      switch (*p_) {
        case '"': scratch += '"'; break;
        case '\\': scratch += '\\'; break;
        case '/': scratch += '/'; break;
        case 'b': scratch += '\b'; break;
        case 'f': scratch += '\f'; break;
        case 'n': scratch += '\n'; break;
        case 'r': scratch += '\r'; break;
        case 't': scratch += '\t'; break;
        default: return false;  // \u (surrogate rules) and invalid escapes: the full parser decides
      }
      run = ++p_;
      continue;
    }
    high = high || c >= 0x80;
    ++p_;
  }
  return false;
}

bool JsonScanner::number_text() noexcept {
  const char* start = p_;
  const auto digit = [this] { return p_ < end_ && *p_ >= '0' && *p_ <= '9'; };
  if (p_ < end_ && *p_ == '-') ++p_;
  if (p_ < end_ && *p_ == '0') {
    ++p_;
  } else if (digit()) {
    while (digit()) ++p_;
  } else {
    return false;
  }
  if (p_ < end_ && *p_ == '.') {
    ++p_;
    if (!digit()) return false;
    while (digit()) ++p_;
  }
  if (p_ < end_ && (*p_ == 'e' || *p_ == 'E')) {
    ++p_;
    if (p_ < end_ && (*p_ == '+' || *p_ == '-')) ++p_;
    if (!digit()) return false;
    while (digit()) ++p_;
  }
  // nlohmann refuses a number that overflows a double; an underflow it would accept is left to it too.
  double value = 0.0;
  const auto [end, ec] = std::from_chars(start, p_, value);
  return ec == std::errc() && end == p_ && std::isfinite(value);
}

std::optional<double> JsonScanner::unsigned_number() noexcept {
  skip_whitespace();
  // "-0" is an integer 0 to nlohmann but -0.0 to from_chars: signed numbers are left to the full parser.
  if (p_ == end_ || *p_ < '0' || *p_ > '9') return std::nullopt;
  // The common duration, a plain decimal of at most 15 digits: its digits are an exact double and so is
  // 10^k for k <= 22, so one division rounds as correctly as strtod (Clinger's fast path).
  {
    static constexpr double kPow10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11,
                                        1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    const auto digit = [this](const char* q) { return q < end_ && *q >= '0' && *q <= '9'; };
    const char* q = p_;
    std::uint64_t digits = 0;
    int count = 0, fraction = 0;
    if (*q == '0') {
      ++q;
    } else {
      for (; digit(q); ++q, ++count) digits = digits * 10 + static_cast<std::uint64_t>(*q - '0');
    }
    bool plain = count <= 15;
    if (plain && q < end_ && *q == '.') {
      ++q;
      for (; digit(q) && count <= 15; ++q, ++count, ++fraction) digits = digits * 10 + static_cast<std::uint64_t>(*q - '0');
      plain = fraction > 0 && count <= 15 && !digit(q);
    }
    if (plain && !(q < end_ && (*q == 'e' || *q == 'E'))) {
      p_ = q;
      const double whole = static_cast<double>(digits);
      return fraction == 0 ? whole : whole / kPow10[fraction];
    }
  }
  const char* start = p_;
  if (!number_text()) return std::nullopt;
  double value = 0.0;
  std::from_chars(start, p_, value);
  return value;
}

std::optional<nlohmann::json> JsonScanner::literal() noexcept {
  skip_whitespace();
  const auto rest = static_cast<std::size_t>(end_ - p_);
  const auto is = [&](std::string_view word) { return rest >= word.size() && std::string_view(p_, word.size()) == word; };
  if (is("true")) {
    p_ += 4;
    return nlohmann::json(true);
  }
  if (is("false")) {
    p_ += 5;
    return nlohmann::json(false);
  }
  if (is("null")) {
    p_ += 4;
    return nlohmann::json(nullptr);
  }
  return std::nullopt;
}

std::optional<std::string_view> JsonScanner::value(std::size_t depth) {
  skip_whitespace();
  if (p_ == end_) return std::nullopt;
  const char* start = p_;
  const char c = *p_;
  if (c == '"') {
    if (!string(scratch_)) return std::nullopt;
  } else if (c == '{' || c == '[') {
    if (depth + 1 > kMaxJsonDepth) return std::nullopt;
    ++p_;
    const char close = c == '{' ? '}' : ']';
    if (!consume(close)) {
      do {
        if (c == '{' && (!string(scratch_) || !consume(':'))) return std::nullopt;
        if (!value(depth + 1)) return std::nullopt;
      } while (consume(','));
      if (!consume(close)) return std::nullopt;
    }
  } else if (c == '-' || (c >= '0' && c <= '9')) {
    if (!number_text()) return std::nullopt;
  } else if (!literal()) {
    return std::nullopt;
  }
  return std::string_view(start, static_cast<std::size_t>(p_ - start));
}

}  // namespace qprio::server

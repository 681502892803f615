#include "server/service/validation.h"

#include <string>

#include "server/service/service_error.h"

namespace qprio::server {

namespace {
bool alnum(char c) noexcept { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'); }
}  // namespace

bool valid_project_name(std::string_view name) noexcept {
  if (name.empty() || name.size() > 128 || !alnum(name[0])) return false;
  for (char c : name.substr(1)) {
    if (!alnum(c) && c != '.' && c != '_' && c != '-') return false;
  }
  return true;
}

bool valid_utf8(std::string_view text) noexcept { return utf8_valid_prefix(text) == text.size(); }

std::size_t utf8_valid_prefix(std::string_view text) noexcept {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = s[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;  // no overlongs
      if (c == 0xED) hi = 0x9F;  // no surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;  // <= U+10FFFF
    } else {
      return i;
    }
    if (i + len > n) return i;
    if (s[i + 1] < lo || s[i + 1] > hi) return i;
    for (std::size_t k = 2; k < len; ++k) {
      if (s[i + k] < 0x80 || s[i + k] > 0xBF) return i;
    }
    i += len;
  }
  return n;
}

bool valid_test_name(std::string_view name) noexcept {
  return !name.empty() && name.size() <= kMaxTestNameBytes && valid_utf8(name);
}

bool valid_file_path(std::string_view path) noexcept {
  return !path.empty() && path.size() <= kMaxFilePathBytes && valid_utf8(path);
}

bool valid_cycle_id(std::string_view id) noexcept {
  if (id.empty() || id.size() > kMaxCycleIdBytes || !valid_utf8(id)) return false;
  for (char c : id) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return false;
  }
  return true;
}

void require_project_name(std::string_view name) {
  if (!valid_project_name(name)) {
    throw ServiceError(ServiceErrorKind::invalid_project, "project",
                       "project name must match ^[A-Za-z0-9][A-Za-z0-9._-]{0,127}$");
  }
}

}  // namespace qprio::server

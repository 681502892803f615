#include "client/changed_files.h"

#include <unordered_set>

namespace qprio::client {

bool is_valid_utf8(std::string_view text) noexcept {
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    std::size_t extra = 0;
    char32_t cp = 0, min = 0;
    if (c < 0x80) {
      ++i;
      continue;
    }
    if ((c & 0xE0) == 0xC0) {
      extra = 1, cp = c & 0x1F, min = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2, cp = c & 0x0F, min = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3, cp = c & 0x07, min = 0x10000;
    } else {
      return false;
    }
    for (std::size_t k = 1; k <= extra; ++k) {
      if (i + k >= text.size()) return false;
      const auto next = static_cast<unsigned char>(text[i + k]);
      if ((next & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (next & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += extra + 1;
  }
  return true;
}

std::vector<std::string> read_changed_files(std::istream& in) {
  std::vector<std::string> files;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    files.push_back(std::move(line));
  }
  return files;
}

std::string fit_changed_files(std::vector<std::string>& files) {
  std::unordered_set<std::string> seen;
  std::vector<std::string> kept;
  kept.reserve(files.size());
  std::size_t too_long = 0, not_utf8 = 0;
  for (std::string& file : files) {
    if (file.size() > kMaxChangedFileBytes) {
      ++too_long;
      continue;
    }
    if (!is_valid_utf8(file)) {
      ++not_utf8;
      continue;
    }
    if (seen.insert(file).second) kept.push_back(std::move(file));
  }
  std::string why;
  if (too_long > 0)
    why = std::to_string(too_long) + " changed paths longer than " + std::to_string(kMaxChangedFileBytes) +
          " bytes left out";
  if (not_utf8 > 0) {
    if (!why.empty()) why += "; ";
    why += std::to_string(not_utf8) + " changed paths that are not valid UTF-8 left out";
  }
  if (kept.size() > kMaxChangedFiles) {
    if (!why.empty()) why += "; ";
    why += std::to_string(kept.size()) + " changed files are more than qpriod reads (" +
           std::to_string(kMaxChangedFiles) + "), so none are sent";
    kept.clear();
  }
  files = std::move(kept);
  return why;
}

}  // namespace qprio::client

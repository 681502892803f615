// The dashboard's files (server/ui/*: HTML, CSS, JS, and Debian's Chart.js), embedded into the binary at build
// time by server/ui/embed_assets.cmake, so qpriod serves its UI offline with no web server beside it.
// Immutable static data; thread-safe.
#pragma once

#include <string_view>
#include <vector>

namespace qprio::ui {

struct Asset {
  std::string_view name;          // file name, e.g. "project.js"
  std::string_view content_type;
  std::string_view bytes;
};

// Every embedded file, ordered by name.
const std::vector<Asset>& assets();
// The file named `name`, or nullptr.
const Asset* find_asset(std::string_view name);

}  // namespace qprio::ui

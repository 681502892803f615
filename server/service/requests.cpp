#include "server/service/requests.h"

#include <algorithm>

namespace qprio::server {

void canonical_changed_files(std::vector<std::string>& files) {
  if (is_canonical_changed_files(files)) return;
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
}

bool is_canonical_changed_files(const std::vector<std::string>& files) noexcept {
  return std::adjacent_find(files.begin(), files.end(), std::greater_equal<>()) == files.end();
}

}  // namespace qprio::server

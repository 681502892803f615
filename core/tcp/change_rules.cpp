#include "core/tcp/change_rules.h"

#include <algorithm>

#include "core/tcp/history_rules.h"
#include "core/tcp/test_file.h"

namespace qprio::tcp {

std::vector<std::size_t> own_file_changed_order(std::span<const std::string> tests,
                                                std::span<const TestHistory* const> histories, const ChangeSet& changes,
                                                const Prioritizer& p) {
  std::vector<std::size_t> order = latest_failure_order(tests, histories, p);
  if (changes.empty()) return order;
  std::vector<char> own(tests.size(), 0);
  for (std::size_t i = 0; i < tests.size(); ++i)
    own[i] = own_file_changed(tests[i], histories[i] ? std::string_view(histories[i]->file) : std::string_view(), changes);
  std::stable_partition(order.begin(), order.end(), [&](std::size_t i) { return own[i] != 0; });
  return order;
}

}  // namespace qprio::tcp

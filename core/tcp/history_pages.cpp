#include "core/tcp/history_pages.h"

namespace qprio::tcp {

std::size_t HistoryPages::memory_bytes() const noexcept {
  std::size_t bytes = pages_.capacity() * sizeof(std::shared_ptr<Page>);
  for (const auto& page : pages_)  // each page, its histories and make_shared's control block counts
    bytes += sizeof(Page) + 2 * sizeof(long) + page->capacity() * sizeof(TestHistory);
  for_each([&](const TestHistory& h) {
    bytes += h.features.capacity() * sizeof(FeatureList::value_type);
    for (const auto& [key, value] : h.features)
      if (key.capacity() > 15) bytes += key.capacity() + 1;  // beyond the small-string buffer
  });
  return bytes;
}

}  // namespace qprio::tcp

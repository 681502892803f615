#include "core/tcp/pair_sampler.h"

namespace qprio::tcp {

void sample_pairs(std::span<const std::uint8_t> failed, std::uint32_t max_pairs, std::uint32_t partners, rl::Rng& rng,
                  std::vector<TestPair>& out) {
  out.clear();
  const std::uint64_t n = failed.size();
  if (n < 2) return;
  if (n * (n - 1) / 2 <= max_pairs) {
    out.reserve(n * (n - 1) / 2);
    for (std::uint32_t i = 0; i < n; ++i)
      for (std::uint32_t j = i + 1; j < n; ++j) out.emplace_back(i, j);
    return;
  }
  out.reserve(max_pairs);
  std::vector<std::uint32_t> fails, passes;
  for (std::uint32_t i = 0; i < n; ++i) (failed[i] ? fails : passes).push_back(i);
  if (!fails.empty() && !passes.empty()) {
    // Half the budget at most goes to failing-vs-passing pairs, so the duration part still sees ties.
    const std::uint64_t budget = max_pairs / 2;
    std::uint64_t per = std::min<std::uint64_t>(partners, passes.size());
    if (per * fails.size() > budget) per = std::max<std::uint64_t>(1, budget / fails.size());
    for (std::uint32_t f : fails) {
      for (std::uint64_t k = 0; k < per && out.size() < budget; ++k) {
        const std::uint32_t p = passes[rng.below(passes.size())];
        // Random side, so neither position of the pair is favoured.
        if (rng.next() & 1)
          out.emplace_back(f, p);
        else
          out.emplace_back(p, f);
      }
    }
  }
  while (out.size() < max_pairs) {
    const auto i = static_cast<std::uint32_t>(rng.below(n));
    auto j = static_cast<std::uint32_t>(rng.below(n - 1));
    if (j >= i) ++j;
    out.emplace_back(i, j);
  }
}

}  // namespace qprio::tcp

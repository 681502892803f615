#include "core/util/percentile.h"

#include <algorithm>
#include <cmath>

namespace qprio::util {

double percentile(std::vector<double> sample, double q) {
  if (sample.empty()) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  std::sort(sample.begin(), sample.end());
  const double position = q * static_cast<double>(sample.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sample.size() - 1);
  const double fraction = position - static_cast<double>(below);
  return sample[below] + (sample[above] - sample[below]) * fraction;
}

}  // namespace qprio::util
